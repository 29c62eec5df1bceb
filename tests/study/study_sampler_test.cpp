// Tests for scenes/study_sampler: per-run draws are deterministic and depend on (master seed,
// run index) only, streams are independent per parameter, every distribution stays in its
// support, relative draws multiply the base scene's values, and the run scenes compile.
#include "scenes/study_sampler.h"

#include <gtest/gtest.h>

#include <algorithm>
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

// ---------------------------------------------------------------------------------------
// sweeps: draw k is the same in every cell

Study LoadSwept(const std::string& sweep, const std::string& parameters) {
  return LoadStudyString("base: " + kScenes + "/paper2d.yaml\nruns: 5\nseed: 9\n" +
                             "controllers: [proposed, {name: proposed-ks5, controller: proposed, "
                             "set: {controller.k_s: 5.0}}, conventional]\n" +
                             "parameters:\n" + parameters + "sweep:\n" + sweep,
                         "study.yaml", kScenes);
}

TEST(StudySamplerSweep, DrawKIsTheSameInEveryCell) {
  const Study s = LoadSwept("  controller.k_g: [4.0, 8.0]\n  disturbance.bound: [0.2, 0.8]\n",
                            "  robots.mass: {scale_uniform: [0.5, 1.5]}\n"
                            "  robots.damping: {scale_uniform: [0.5, 1.5]}\n"
                            "  disturbance.frequencies_hz: {uniform: [0.05, 1.0]}\n"
                            "  robots.layout.jitter: {uniform: [0.0, 0.05]}\n");
  ASSERT_EQ(CellCount(s), 4);
  for (int64_t run = 0; run < 3; ++run) {
    const RunDraw first = DrawRun(s, run, 0);
    ASSERT_FALSE(first.error) << *first.error;
    const Scene a = CompileRunScene(s, first, "proposed");
    for (int64_t cell = 1; cell < 4; ++cell) {
      const RunDraw draw = DrawRun(s, run, cell);
      ASSERT_FALSE(draw.error) << *draw.error;
      EXPECT_EQ(draw.seed, first.seed);
      EXPECT_EQ(draw.values, first.values);
      EXPECT_EQ(draw.per_robot, first.per_robot);
      for (const std::string& controller : s.controllers) {
        const Scene b = CompileRunScene(s, draw, controller);
        EXPECT_EQ(b.seed, a.seed);
        ASSERT_EQ(b.robots.size(), a.robots.size());
        for (size_t i = 0; i < a.robots.size(); ++i) {
          EXPECT_EQ(b.robots[i].mass, a.robots[i].mass);
          EXPECT_EQ(b.robots[i].damping, a.robots[i].damping);
          EXPECT_EQ(b.robots[i].position, a.robots[i].position);
          EXPECT_EQ(b.robots[i].velocity, a.robots[i].velocity);
        }
        EXPECT_EQ(b.disturbance.frequencies_hz, a.disturbance.frequencies_hz);
      }
    }
    // ... while the cell's own values differ
    EXPECT_EQ(CompileRunScene(s, DrawRun(s, run, 3), "proposed").disturbance.bound, 0.8);
    EXPECT_EQ(a.disturbance.bound, 0.2);
    // and another draw is another draw
    EXPECT_NE(DrawRun(s, run + 1, 0).values, first.values);
  }
}

TEST(StudySamplerSweep, TheCellAndTheControllerVariantReachTheScene) {
  const Study s =
      LoadSwept("  controller.k_g: [4.0, 8.0]\n", "  disturbance.bound: {uniform: [0.0, 1.0]}\n");
  const RunDraw draw = DrawRun(s, 2, 1);
  EXPECT_EQ(draw.cell, 1);
  EXPECT_NE(std::find(draw.overrides.begin(), draw.overrides.end(), "controller.k_g=8.0"),
            draw.overrides.end());
  const Scene plain = CompileRunScene(s, draw, "proposed");
  const Scene variant = CompileRunScene(s, draw, "proposed-ks5");
  const Scene conventional = CompileRunScene(s, draw, "conventional");
  EXPECT_EQ(plain.controller.kind, ControllerKind::kProposed);
  EXPECT_EQ(variant.controller.kind, ControllerKind::kProposed);
  EXPECT_EQ(conventional.controller.kind, ControllerKind::kConventional);
  ASSERT_FALSE(plain.controller.gains.empty());
  EXPECT_EQ(plain.controller.gains[0].k_s, 10.0);
  EXPECT_EQ(variant.controller.gains[0].k_s, 5.0);
  EXPECT_EQ(plain.controller.gains[0].k_g, 8.0);
  EXPECT_EQ(variant.controller.gains[0].k_g, 8.0);
  EXPECT_EQ(CompileRunScene(s, DrawRun(s, 2, 0), "proposed").controller.gains[0].k_g, 4.0);
}
}  // namespace
}  // namespace rt
