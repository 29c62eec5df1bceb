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
