// The independent FCL obstacle check (physics/obstacle_monitor) in the closed loop, on the
// shipped obstacle scenes, both controllers:
//  - every checked step's FCL clearance agrees with the controller's analytic clearance of the
//    same state (the monitor checks x(t_k), the state the controller saw), to 1e-6 m;
//  - the summary carries both figures, no robot-obstacle contact, and FCL's minimum stays above
//    obstacle.r;
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "app/sim/simulation.h"
#include "scenes/scene_loader.h"

namespace rt {
namespace {

Scene LoadShipped(const std::string& name, const std::vector<std::string>& overrides) {
  return LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name + ".yaml",
                       overrides);
}

struct SceneCase {
  std::string scene, controller;
};

class ObstacleMonitorScenes : public ::testing::TestWithParam<SceneCase> {};

TEST_P(ObstacleMonitorScenes, FclClearanceAgreesWithTheControllersEveryStep) {
  const SceneCase c = GetParam();
  const Scene scene = LoadShipped(c.scene, {"controller.type=" + c.controller});
  ASSERT_FALSE(scene.controller.obstacles.empty());
  ASSERT_EQ(scene.monitor.check_every, 1);
  Simulation sim(scene);
  long compared = 0;
  double max_difference = 0.0;
  const double R = scene.controller.obstacles.gains.R;
  while (sim.step_index() < scene.steps() && sim.Step()) {
    const StepMetrics& m = sim.metrics();
    const double analytic = m.min_clearance_obstacles_controller, fcl = m.min_clearance_obstacles;
    EXPECT_EQ(m.obstacle_contact_pairs, 0);
    // both see the pairs within R (the controller's broadphase reports within R too)
    if (std::isfinite(analytic) && analytic < R && std::isfinite(fcl)) {
      max_difference = std::max(max_difference, std::abs(analytic - fcl));
      ++compared;
    }
  }
  EXPECT_FALSE(sim.stop_reason().has_value()) << sim.stop_reason().value_or("");
  EXPECT_GT(compared, scene.steps() / 20);
  EXPECT_LT(max_difference, 1e-6);
  std::printf("%s %s: %ld steps compared, max |FCL - analytic| = %.3g m\n", c.scene.c_str(),
              c.controller.c_str(), compared, max_difference);
}

TEST_P(ObstacleMonitorScenes, SummaryReportsTheFclFigure) {
  const SceneCase c = GetParam();
  const Scene scene = LoadShipped(c.scene, {"controller.type=" + c.controller});
  const RunSummary s = RunScene(scene);
  SCOPED_TRACE(s.failure_reason.value_or(""));
  EXPECT_TRUE(s.success);
  EXPECT_EQ(s.obstacle_collision_steps, 0);
  EXPECT_GT(s.min_clearance_obstacles, scene.controller.obstacles.gains.r);
  EXPECT_LT(s.min_clearance_obstacles, scene.controller.obstacles.gains.R);
  // the final state is checked by FCL too, so FCL's minimum is at most the controller's
  EXPECT_LE(s.min_clearance_obstacles, s.min_clearance_obstacles_controller + 1e-6);
  EXPECT_GT(s.min_clearance_obstacles, s.min_clearance_obstacles_controller - 0.05);
}

INSTANTIATE_TEST_SUITE_P(
    Shipped, ObstacleMonitorScenes,
    ::testing::Values(SceneCase{"corridor2d", "proposed"}, SceneCase{"corridor2d", "conventional"},
                      SceneCase{"forest2d", "proposed"}, SceneCase{"forest2d", "conventional"},
                      SceneCase{"gate3d", "proposed"}, SceneCase{"gate3d", "conventional"}),
    [](const auto& info) { return info.param.scene + "_" + info.param.controller; });

}  // namespace
}  // namespace rt
