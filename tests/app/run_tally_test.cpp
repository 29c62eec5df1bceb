// The one run tally (app/sim/run_tally.h): a Simulation stepped by hand with a RunTally gives
// RunScene's summary, key for key, on a plain scene, an obstacle scene and with touching
// robots checked every third step.
#include "app/sim/run_tally.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "app/output/run_outputs.h"
#include "scenes/scene_loader.h"

namespace rt {
namespace {

constexpr const char* kTreeNearTheStart =
    "obstacles=[{shape: sphere, center: [-9.9, 0.4], radius: 0.3}]";

Scene Load(const std::string& name, const std::vector<std::string>& overrides) {
  return LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name, overrides);
}

/// summary.json without the figures that are wall time.
std::string Reproducible(RunSummary s) {
  s.wall_seconds = s.realtime_factor = 0.0;
  s.stage_seconds = {};
  return SummaryJson(s);
}

RunSummary Stepped(const Scene& scene) {
  Simulation sim(scene);
  RunTally tally(scene);
  while (sim.step_index() < scene.steps()) {
    const bool ok = sim.Step();
    tally.OnStep(sim);
    if (!ok) break;
  }
  return tally.Finish(sim, 1.0, 0.0);
}

TEST(RunTally, SteppedEqualsRunSceneOnAPlainScene) {
  const Scene scene = Load("paper2d.yaml", {"duration=1"});
  const RunSummary ran = RunScene(scene);
  EXPECT_TRUE(ran.completed);
  EXPECT_EQ(Reproducible(Stepped(scene)), Reproducible(ran));
}

TEST(RunTally, SteppedEqualsRunSceneWithObstacles) {
  // one tree 0.5 m from the nearest robot: within the barrier's reach from the first step
  const Scene scene = Load("forest2d.yaml", {"duration=2", kTreeNearTheStart});
  const RunSummary ran = RunScene(scene);
  ASSERT_TRUE(ran.has_obstacles);
  EXPECT_LT(ran.min_clearance_obstacles, 0.6);  // FCL: some robot came within reach
  EXPECT_LT(ran.min_clearance_obstacles_controller, 0.6);
  const RunSummary stepped = Stepped(scene);
  EXPECT_EQ(stepped.min_clearance_obstacles, ran.min_clearance_obstacles);
  EXPECT_EQ(stepped.min_clearance_obstacles_controller, ran.min_clearance_obstacles_controller);
  EXPECT_EQ(Reproducible(stepped), Reproducible(ran));
}

// The actuator-limit and input-jump figures against values counted by hand: three robots of
// max_force 2 N driven by a chosen input through 500 steps (dt 1 ms).
//   robot 0: 3 N along x for steps [0, 120), 1 N for [120, 200), 3 N along y for [200, 260)
//   robot 1: 2.5 N for [300, 450): the longest episode, 150 steps
//   robot 2: 6 N at step 400 alone and 5 N at step 480 alone (a jump of exactly the threshold
//            is not counted: "exceeds")
std::vector<Vec3> HandInput(long k) {
  std::vector<Vec3> tau(3, Vec3::Zero());
  if (k < 120)
    tau[0] = Vec3(3, 0, 0);
  else if (k < 200)
    tau[0] = Vec3(1, 0, 0);
  else if (k < 260)
    tau[0] = Vec3(0, 3, 0);
  if (k >= 300 && k < 450) tau[1] = Vec3(2.5, 0, 0);
  if (k == 400) tau[2] = Vec3(6, 0, 0);
  if (k == 480) tau[2] = Vec3(0, 5, 0);
  return tau;
}

TEST(RunTally, SaturationEpisodesAndInputJumpsHaveTheirCountedValues) {
  const Scene scene = Load("smoke.yaml", {"duration=0.5", "robots.max_force=2.0",
                                          "disturbance.bound=0", "monitor.check_every=1"});
  Simulation sim(scene);
  RunTally tally(scene);
  while (sim.step_index() < scene.steps()) {
    ASSERT_TRUE(sim.Step(HandInput(sim.step_index())));
    tally.OnStep(sim);
  }
  const RunSummary s = tally.Finish(sim, 1.0, 0.0);
  ASSERT_TRUE(s.completed);
  ASSERT_EQ(s.steps, 500);
  // saturated robot-steps: 120 + 60 (robot 0) + 150 (robot 1) + 1 + 1 (robot 2), of 3 x 500
  EXPECT_DOUBLE_EQ(s.saturated_fraction, 332.0 / 1500.0);
  EXPECT_DOUBLE_EQ(s.longest_saturation_s, 150 * 0.001);
  // jumps: 2 (step 120), sqrt(10) (200), 3 (260), 2.5 (300, 450), 6 (400, 401), 5 (480, 481)
  EXPECT_DOUBLE_EQ(s.peak_tau_jump, 6.0);
  EXPECT_EQ(s.tau_jump_steps, 2);
  // what the plant received is clipped to 2 N; the commanded peak is 6 N
  EXPECT_LE(s.peak_tau_applied, 2.0 * (1 + 1e-15));
  EXPECT_DOUBLE_EQ(s.peak_tau_norm, 6.0);
}

TEST(RunTally, CountsCollisionStepsOncePerCheckedStep) {
  // a weak, short-range collision potential: robots touch, the monitors check every 3rd step
  const Scene scene =
      Load("paper2d.yaml", {"duration=2", "monitor.check_every=3", "controller.k_p=0.001",
                            "controller.r=0.05", "controller.R=0.06"});
  const RunSummary ran = RunScene(scene);
  ASSERT_GT(ran.collision_steps, 0);
  EXPECT_LE(ran.collision_steps, scene.steps() / 3 + 1);
  EXPECT_FALSE(ran.success);
  EXPECT_EQ(Reproducible(Stepped(scene)), Reproducible(ran));
}

TEST(RunTally, PartialSaysTheRunHasNotEnded) {
  const Scene scene = Load("smoke.yaml", {});
  Simulation sim(scene);
  RunTally tally(scene);
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(sim.Step());
    tally.OnStep(sim);
  }
  const RunSummary s = tally.Partial(sim, 0.5, 0.25);
  EXPECT_FALSE(s.completed);
  EXPECT_FALSE(s.success);
  EXPECT_EQ(s.steps, 10);
  ASSERT_TRUE(s.failure_reason);
  EXPECT_NE(s.failure_reason->find("has not ended (step 10 of"), std::string::npos);
  EXPECT_EQ(s.wall_seconds, 0.5);
  EXPECT_EQ(s.stage_seconds[static_cast<int>(Stage::kRecording)], 0.25);
}

}  // namespace
}  // namespace rt
