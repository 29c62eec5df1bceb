// Tests for scenes/study_sampler: per-run draws are deterministic and depend on (master seed,
// run index) only, streams are independent per parameter, every distribution stays in its
// support, relative draws multiply the base scene's values, and the run scenes compile.
#include "scenes/study_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "scenes/scene_loader.h"

namespace rt {
namespace {

const std::string kScenes = std::string(REGIONTRACK_SOURCE_DIR) + "/scenes";

Study Load(const std::string& parameters, const std::string& extra = "") {
  return LoadStudyString("base: " + kScenes + "/smoke.yaml\nruns: 50\nseed: 4\n" + extra +
                             "parameters:\n" + parameters,
                         "study.yaml", kScenes);
}

TEST(StudySampler, RunSeedsComeFromTheMasterSeedAndTheRunIndex) {
  const Study s = Load("  disturbance.bound: {uniform: [0, 1]}\n");
  EXPECT_EQ(RunSeed(s, 7), DeriveSeed(4, 7));
  const RunDraw d = DrawRun(s, 7);
  EXPECT_EQ(d.seed, DeriveSeed(4, 7));
  EXPECT_NE(std::find(d.overrides.begin(), d.overrides.end(), "seed=" + std::to_string(d.seed)),
            d.overrides.end());
  EXPECT_NE(DrawRun(s, 8).values, d.values);
}

TEST(StudySampler, DrawsAreDeterministic) {
  const Study s =
      Load("  disturbance.bound: {uniform: [0, 1]}\n  robots.mass: {scale_uniform: [0.5, 1.5]}\n");
  for (int64_t run = 0; run < 10; ++run) {
    const RunDraw a = DrawRun(s, run), b = DrawRun(s, run);
    EXPECT_EQ(a.overrides, b.overrides);
    EXPECT_EQ(a.values, b.values);
    EXPECT_EQ(a.per_robot, b.per_robot);
  }
}

TEST(StudySampler, AddingAParameterLeavesTheOthersDrawsAlone) {
  const Study one = Load("  disturbance.bound: {uniform: [0, 1]}\n");
  const Study two =
      Load("  controller.k_g: {uniform: [1, 9]}\n  disturbance.bound: {uniform: [0, 1]}\n");
  for (int64_t run = 0; run < 10; ++run)
    EXPECT_EQ(DrawRun(one, run).values[0], DrawRun(two, run).values[1]);
}

TEST(StudySampler, EveryDistributionStaysInItsSupport) {
  const Study s = Load(R"(  disturbance.bound: {uniform: [0.2, 0.4]}
  controller.k_g: {log_normal: {mu: 0.0, sigma: 0.5}}
  controller.k_s: {truncated_normal: {mean: 10, std: 5, min: 8, max: 11}}
  controller.alpha: {choice: {values: [1, 2, 3], weights: [1, 0, 1]}}
  controller.k_p: {normal: {mean: 0.5, std: 0.0}}
)");
  int threes = 0;
  for (int64_t run = 0; run < s.runs; ++run) {
    const RunDraw d = DrawRun(s, run);
    ASSERT_EQ(d.values.size(), 5u);
    const double bound = std::stod(d.values[0]);
    EXPECT_GE(bound, 0.2);
    EXPECT_LT(bound, 0.4);
    EXPECT_GT(std::stod(d.values[1]), 0.0);
    const double k_s = std::stod(d.values[2]);
    EXPECT_GE(k_s, 8.0);
    EXPECT_LE(k_s, 11.0);
    EXPECT_NE(d.values[3], "2");  // weight 0: never drawn
    threes += d.values[3] == "3";
    EXPECT_EQ(d.values[4], "0.5");
  }
  EXPECT_GT(threes, 10);
  EXPECT_LT(threes, 40);
}

TEST(StudySampler, ScaleDrawsMultiplyTheRunsOwnBaseValues) {
  const Study s = Load(
      "  robots.mass: {scale_uniform: [0.5, 1.5]}\n"
      "  robots.damping: {scale_uniform: [2, 2]}\n");
  for (int64_t run = 0; run < 5; ++run) {
    const RunDraw d = DrawRun(s, run);
    ASSERT_FALSE(d.error);
    ASSERT_EQ(d.per_robot.size(), 2u);
    // the base scene with the run's seed: mass 1.5, damping uniform [0.5, 1.5) per robot
    const Scene base =
        LoadSceneString(s.base_yaml, s.base_source, {"seed=" + std::to_string(d.seed)});
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_GE(d.per_robot[0][i], 0.75);
      EXPECT_LT(d.per_robot[0][i], 2.25);
      EXPECT_EQ(d.per_robot[1][i], 2.0 * base.robots[i].damping);
    }
    const Scene scene = CompileRunScene(s, d, "conventional");
    EXPECT_EQ(scene.controller.kind, ControllerKind::kConventional);
    EXPECT_EQ(scene.seed, d.seed);
    for (size_t i = 0; i < 3; ++i) EXPECT_EQ(scene.robots[i].mass, d.per_robot[0][i]);
    EXPECT_EQ(std::stod(d.values[1]),
              *std::min_element(d.per_robot[0].begin(), d.per_robot[0].end()));
  }
}

TEST(StudySampler, ASharedDrawIsTheSameForEveryEntry) {
  const Study s = Load(
      "  robots.mass: {uniform: [1, 2], per_entry: false}\n"
      "  region.rows.0.semi_axes: {scale_uniform: [0.5, 1.5], per_entry: false}\n");
  const RunDraw d = DrawRun(s, 3);
  EXPECT_EQ(d.per_robot[0][0], d.per_robot[0][1]);
  EXPECT_EQ(d.per_robot[0][1], d.per_robot[0][2]);
  // semi_axes [2, 1.5] times one factor (columns 3 and 4, after robots.mass mean/min/max)
  EXPECT_DOUBLE_EQ(std::stod(d.values[3]) / 2.0, std::stod(d.values[4]) / 1.5);
}

TEST(StudySampler, AChoiceOfValuesIsPassedAsYaml) {
  const Study s = Load("  disturbance.direction: {choice: [random, [1, 0]]}\n");
  bool saw_vector = false;
  for (int64_t run = 0; run < 20; ++run) {
    const RunDraw d = DrawRun(s, run);
    saw_vector |= d.values[0] == "[1, 0]";
    const Scene scene = CompileRunScene(s, d, "proposed");
    EXPECT_EQ(scene.disturbance.random_direction, d.values[0] == "random");
  }
  EXPECT_TRUE(saw_vector);
}

TEST(StudySampler, AnInvalidRunSceneIsReportedNotThrown) {
  const Study s = Load("  robots.radius: {choice: [-1.0]}\n  robots.mass: {uniform: [1, 2]}\n");
  const RunDraw d = DrawRun(s, 0);
  ASSERT_TRUE(d.error.has_value());
  EXPECT_NE(d.error->find("robots.radius"), std::string::npos) << *d.error;
  EXPECT_TRUE(d.per_robot.empty());
}

}  // namespace
}  // namespace rt
