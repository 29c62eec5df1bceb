// The independent FCL obstacle check (physics/obstacle_monitor) in the closed loop, on the
// shipped obstacle scenes, both controllers:
//  - every checked step's FCL clearance agrees with the controller's analytic clearance of the
//    same state (the monitor checks x(t_k), the state the controller saw), to 1e-6 m;
//  - the summary carries both figures, no robot-obstacle contact, and FCL's minimum stays above
//    obstacle.r;
//  - a mesh the loader accepts has one sign everywhere: the loader's distance (core's winding
//    number), the controller's at run time (FCL's nearest triangle, pseudo-normal sign) and the
//    monitor's FCL clearance; inverted and flat meshes are refused at load;
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "app/sim/simulation.h"
#include "physics/obstacle_monitor.h"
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

/// The shipped rock's OBJ text with every face's last two corners swapped (inside out) when
/// `reversed`.
std::string RockObj(bool reversed) {
  std::ifstream in(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/meshes/rock.obj");
  std::string text, line;
  while (std::getline(in, line)) {
    if (reversed && line.rfind("f ", 0) == 0) {
      std::istringstream words(line.substr(2));
      std::string a, b, c;
      words >> a >> b >> c;
      line = "f " + a + " " + c + " " + b;
    }
    text += line + "\n";
  }
  return text;
}

TEST(MeshObstacleAgreement, AMeshTheLoaderAcceptsHasOneSignAtLoadAndRunTime) {
  struct Candidate {
    std::string name, obj;
    bool accepted;
  };
  const std::string sheet = "v 3 0 0\nv 4 0 0\nv 3 1 0\nf 13 14 15\nf 13 15 14\n";
  const std::vector<Candidate> candidates = {
      {"rock", RockObj(false), true},
      {"rock_inside_out", RockObj(true), false},
      {"rock_and_a_two_sided_triangle", RockObj(false) + sheet, false},
      {"two_sided_triangle", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n", false}};
  for (const Candidate& c : candidates) {
    SCOPED_TRACE(c.name);
    const std::filesystem::path obj =
        std::filesystem::temp_directory_path() / ("regiontrack_mesh_agreement_" + c.name + ".obj");
    std::ofstream(obj) << c.obj;
    const std::string yaml =
        "name: t\ndim: 3\nduration: 1.0\n"
        "robots:\n  layout: {type: list, positions: [[10, 10, 10], [11, 10, 10]]}\n"
        "region:\n  rows: [{shape: ellipsoid, semi_axes: [2, 1, 1]}]\n"
        "  motion: {origin: [10, 10, 10]}\n"
        "obstacles:\n  - {shape: mesh, file: " +
        obj.string() + "}\n";
    Scene scene;
    try {
      scene = LoadSceneString(yaml, "test.yaml");
    } catch (const SceneError& e) {
      EXPECT_FALSE(c.accepted) << e.what();
      continue;
    }
    EXPECT_TRUE(c.accepted) << "loaded";
    const Obstacle& loaded = scene.controller.obstacles.obstacles.at(0);
    std::vector<Obstacle> run = {loaded};
    InjectFclMeshDistance(run);  // what the controller measures during a run
    const std::vector<double> radii = {0.1};
    const ObstacleMonitor monitor(run, radii, 1.0);
    Vec3 lo, hi;
    loaded.mesh->Bounds(lo, hi);
    const Vec3 mid = 0.5 * (lo + hi), half = 0.7 * (hi - lo).cwiseMax(Vec3::Constant(0.5));
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const ObstaclePose pose = EvaluateObstaclePose(loaded, 0.0);
    int disagree = 0, inside = 0;
    constexpr double kRadius = 1e-3;
    for (int trial = 0; trial < 2000; ++trial) {
      const Vec3 y = mid + Vec3(u(rng), u(rng), u(rng)).cwiseProduct(half);
      const double at_load = DistanceToObstacle(loaded, pose, y).distance;
      if (std::abs(at_load) < 1e-6) continue;
      const double controller = DistanceToObstacle(run[0], pose, y).distance;
      const double fcl = monitor.Clearance(0, y, kRadius, 0.0) + kRadius;
      if (std::signbit(at_load) != std::signbit(controller) ||
          std::signbit(at_load) != std::signbit(fcl))
        ++disagree;
      inside += at_load < 0.0;
    }
    EXPECT_EQ(disagree, 0);
    EXPECT_GT(inside, 100);
  }
}

}  // namespace
}  // namespace rt
