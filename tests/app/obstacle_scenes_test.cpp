// The obstacle scenes' claims, measured through the whole closed loop (Bullet, FCL, the
// controller's analytic obstacle distance), for both controllers with the same gains:
//  - corridor2d: the region narrows and stretches through the gap between two walls and
//    recovers; every robot stays inside the whole run, no robot comes within obstacle.r of a
//    wall, all end beyond the walls. Without the narrowing the walls push robots out of the
//    region (the barrier still keeps them clear): the narrowing is what the scene shows;
//  - forest2d: the region sweeps over a field of circles; tracked at the end, no robot within
//    obstacle.r of a tree, the trees were sensed;
//  - gate3d: a tumbling rock (OBJ mesh) crosses the region's path; robots give way, no robot
//    within obstacle.r of it, all back inside after it has passed;
//  - an obstacle too fast for the barrier stops the run naming robot and obstacle;
//  - obstacles (meshes too) keep a run bit-identical across thread counts, also with the
//    monitors on the second core;
//  - SceneWarnings warns of a stiff barrier (robots starting deep in it) and not for the
//    shipped obstacle scenes; the stiffness includes the region's stretch |Abar^T grad d|^2,
//    at the start and bounded over the run;
//  - a concave mesh (a bipyramid with a dent) is refused at load naming the file key and a
//    reflex edge;
//  - squeeze2d: the walls hold robots out of the region (max f above 0.5 for both controllers),
//    both complete, tracked and clear of the walls, and the two controllers' runs differ;
//  - controller.obstacle.potential: smooth removes the obstacle barrier's input jumps on
//    corridor2d (with the smooth pair and region potentials: 6 steps above 5 N, up to 20 N,
//    become none, below 1 N), keeps every clearance above r; bad values are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "app/sim/scene_checks.h"
#include "app/sim/simulation.h"
#include "scenes/scene_loader.h"
#include "tests/app/obstacle_test_scenes.h"

namespace rt {
namespace {

Scene LoadShipped(const std::string& name, const std::vector<std::string>& overrides) {
  return LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name + ".yaml",
                       overrides);
}

void ExpectClearOfObstacles(const Scene& scene, const RunSummary& s) {
  ASSERT_TRUE(s.has_obstacles);
  EXPECT_GT(s.min_clearance_obstacles_controller, scene.controller.obstacles.gains.r);
  // the obstacles were within sensing range: the barrier acted
  EXPECT_LT(s.min_clearance_obstacles_controller, scene.controller.obstacles.gains.R);
  EXPECT_EQ(s.collision_steps, 0);
  EXPECT_GT(s.min_sep_T, s.safe_distance_r);
}

class ObstacleScenes : public ::testing::TestWithParam<std::string> {};

TEST_P(ObstacleScenes, CorridorRegionNarrowsThroughTheGapAndRecovers) {
  const Scene scene = LoadShipped("corridor2d", {"controller.type=" + GetParam()});
  Simulation sim(scene);
  double min_x_at_end = 0.0;
  RunSummary s = RunScene(scene);
  SCOPED_TRACE(s.failure_reason.value_or(""));
  EXPECT_TRUE(s.success);
  ASSERT_TRUE(s.time_all_inside.has_value());
  EXPECT_EQ(*s.time_all_inside, 0.0);  // inside (within tolerance) at every step
  ExpectClearOfObstacles(scene, s);
  // beyond the walls at the end (the wall faces are at x = +-0.5)
  while (sim.step_index() < scene.steps() && sim.Step()) {
  }
  min_x_at_end = sim.positions()[0].x();
  for (const Vec3& p : sim.positions()) min_x_at_end = std::min(min_x_at_end, p.x());
  EXPECT_GT(min_x_at_end, 5.0);
  std::printf("corridor2d %s: min obstacle clearance %.4f m, peak |tau| %.3f N\n",
              GetParam().c_str(), s.min_clearance_obstacles_controller, s.peak_tau_norm);
}

TEST_P(ObstacleScenes, ForestIsSweptWithoutTouchingATree) {
  const Scene scene = LoadShipped("forest2d", {"controller.type=" + GetParam()});
  const RunSummary s = RunScene(scene);
  SCOPED_TRACE(s.failure_reason.value_or(""));
  EXPECT_TRUE(s.success);
  ASSERT_TRUE(s.time_all_inside.has_value());
  EXPECT_LT(*s.time_all_inside, s.duration - 5.0);
  EXPECT_EQ(s.final_n_inside, s.n_robots);
  ExpectClearOfObstacles(scene, s);
  std::printf(
      "forest2d %s: min obstacle clearance %.4f m, all inside from %.3f s, peak |tau| "
      "%.3f N\n",
      GetParam().c_str(), s.min_clearance_obstacles_controller, *s.time_all_inside,
      s.peak_tau_norm);
}

TEST_P(ObstacleScenes, GateRockCrossesThePathAndTheRegionRecloses) {
  const Scene scene = LoadShipped("gate3d", {"controller.type=" + GetParam()});
  ASSERT_EQ(scene.controller.obstacles.obstacles.size(), 1u);
  ASSERT_EQ(scene.controller.obstacles.obstacles[0].shape, ObstacleShape::kMesh);
  const RunSummary s = RunScene(scene);
  SCOPED_TRACE(s.failure_reason.value_or(""));
  EXPECT_TRUE(s.success);
  ASSERT_TRUE(s.time_all_inside.has_value());
  // the rock crosses the region around t = 16 s and pushes robots out; they are back after it
  EXPECT_GT(*s.time_all_inside, 14.0);
  EXPECT_LT(*s.time_all_inside, 25.0);
  ExpectClearOfObstacles(scene, s);
  std::printf(
      "gate3d %s: min obstacle clearance %.4f m, all inside from %.3f s, peak |tau| "
      "%.3f N\n",
      GetParam().c_str(), s.min_clearance_obstacles_controller, *s.time_all_inside,
      s.peak_tau_norm);
}

INSTANTIATE_TEST_SUITE_P(Controllers, ObstacleScenes,
                         ::testing::Values("proposed", "conventional"));

TEST(ObstacleScenesContrast, WithoutNarrowingTheWallsPushRobotsOutOfTheRegion) {
  const Scene scene = LoadShipped("corridor2d", {"region.motion.scale=1.0"});
  const RunSummary s = RunScene(scene);
  // still clear of the walls (the barrier) but out of the region while passing the gap
  EXPECT_GT(s.min_clearance_obstacles_controller, scene.controller.obstacles.gains.r);
  ASSERT_TRUE(s.time_all_inside.has_value());
  EXPECT_GT(*s.time_all_inside, 15.0);
}

TEST(ObstacleScenesStop, AnObstacleTooFastForTheBarrierStopsTheRun) {
  const Scene scene = LoadSceneString(
      "name: ram\ndim: 2\nduration: 2.0\n"
      "robots:\n  layout: {type: list, positions: [[0, 0], [0, 3]]}\n"
      "region:\n  rows: [{shape: ellipse, semi_axes: [5, 5]}]\n"
      "obstacles:\n"
      "  - {shape: sphere, center: [0, 0], radius: 0.3,\n"
      "     motion: {origin: [{ramp: {initial: -5, rate: 400}}, 0]}}\n",
      "ram.yaml");
  const RunSummary s = RunScene(scene);
  EXPECT_FALSE(s.completed);
  ASSERT_TRUE(s.failure_reason.has_value());
  EXPECT_NE(s.failure_reason->find("robot 0 came within 0.25 m of obstacle 0 (sphere)"),
            std::string::npos)
      << *s.failure_reason;
  EXPECT_LE(s.min_clearance_obstacles_controller, 0.25);
}

/// Every step's state and obstacle figures, bit for bit.
class StepHash : public RunObserver {
 public:
  void OnStep(const Simulation& sim) override {
    for (const Vec3& x : sim.positions())
      for (int k = 0; k < 3; ++k) Mix(x[k]);
    for (const Vec3& tau : sim.applied_input())
      for (int k = 0; k < 3; ++k) Mix(tau[k]);
    const StepMetrics& m = sim.metrics();
    Mix(m.min_clearance_obstacles);  // the FCL obstacle monitor (on the worker when overlapped)
    Mix(m.min_clearance_obstacles_controller);
    Mix(m.min_clearance_world);
    Mix(m.min_sep_T);
    ++steps;
  }
  uint64_t hash = 1469598103934665603ULL;
  long steps = 0;

 private:
  void Mix(double value) { hash = (hash ^ std::bit_cast<uint64_t>(value)) * 1099511628211ULL; }
};

/// The scene's run on one thread, with the loops split across two (from one robot on), and
/// with the loops serial and the monitors and disturbances on the second core (the default
/// for a single run below parallel_min_robots): the same every step.
void ExpectBitIdenticalAcrossThreadCounts(const Scene& scene) {
  StepHash one, split, overlapped;
  const RunSummary a = RunScene(scene, {&one}, SimulationOptions{1, 2000, 1});
  const RunSummary b = RunScene(scene, {&split}, SimulationOptions{2, 1, 1});
  const RunSummary c = RunScene(scene, {&overlapped}, SimulationOptions{2, 2000, 1});
  EXPECT_EQ(one.steps, scene.steps());
  EXPECT_EQ(one.hash, split.hash);
  EXPECT_EQ(one.hash, overlapped.hash);
  EXPECT_EQ(split.steps, one.steps);
  EXPECT_EQ(overlapped.steps, one.steps);
  for (const RunSummary* s : {&b, &c}) {
    EXPECT_EQ(std::bit_cast<uint64_t>(a.min_clearance_obstacles_controller),
              std::bit_cast<uint64_t>(s->min_clearance_obstacles_controller));
    EXPECT_EQ(std::bit_cast<uint64_t>(a.peak_tau_norm), std::bit_cast<uint64_t>(s->peak_tau_norm));
    EXPECT_EQ(std::bit_cast<uint64_t>(a.final_max_s), std::bit_cast<uint64_t>(s->final_max_s));
  }
  // the obstacles were sensed by the controller and measured by the monitor
  EXPECT_LT(a.min_clearance_obstacles_controller, scene.controller.obstacles.gains.R);
  EXPECT_LT(a.min_clearance_obstacles, scene.controller.obstacles.gains.R);
}

TEST(ObstacleScenesDeterminism, BitIdenticalAcrossThreadCounts) {
  ExpectBitIdenticalAcrossThreadCounts(LoadShipped("forest2d", {"duration=12"}));
}

// Meshes: the controller's nearest-triangle query (FCL's BVH) on the main thread and the
// obstacle monitor's on the worker, at the same time (a short run: the TSan stage runs it).
TEST(ObstacleScenesDeterminism, MeshesBitIdenticalAcrossThreadCounts) {
  // test::Obstacles3dScene (two rocks, one static, one drifting and tumbling; a sphere, a box
  // and a capsule), with disturbances
  const std::string yaml =
      test::Obstacles3dScene("meshes3d", 0.3) +
      "disturbance: {type: sinusoid, bound: 0.5, frequencies_hz: [0.2, 0.5]}\n";
  ExpectBitIdenticalAcrossThreadCounts(
      LoadSceneString(yaml, std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/meshes3d.yaml"));
}

TEST(ObstacleScenes, AStiffBarrierAtTheStartIsWarnedOf) {
  auto stiff = [](const std::vector<std::string>& warnings) {
    for (const std::string& w : warnings)
      if (w.find("obstacle barrier stiffness") != std::string::npos) return true;
    return false;
  };
  for (const std::string name : {"corridor2d", "forest2d", "gate3d"})
    EXPECT_FALSE(stiff(SceneWarnings(LoadShipped(name, {})))) << name;
  // a robot starting at clearance 0.118 m in a band r 0.05 .. R 0.3 m (the step benchmark's
  // dense grid): M_hat U'' dt / M is about 25
  const std::string yaml =
      "name: stiff\ndim: 2\nduration: 1.0\ndt: 0.001\nrobots:\n"
      "  layout: {type: list, positions: [[0.0, 0.0]]}\n  radius: 0.1\n  mass: 1.0\n  damping: "
      "1.0\n"
      "region:\n  rows: [{shape: ellipse, semi_axes: [2.0, 2.0]}]\n"
      "obstacles:\n  - {shape: sphere, center: [0.418, 0.0], radius: 0.2}\n"
      "controller: {theta_hat0: [1.0, 1.0], obstacle: {k: 0.5, R: 0.3, r: 0.05}}\n";
  const std::vector<std::string> warnings = SceneWarnings(LoadSceneString(yaml, "stiff.yaml"));
  ASSERT_TRUE(stiff(warnings));
  // a small gain is not stiff
  EXPECT_FALSE(stiff(SceneWarnings(
      LoadSceneString(yaml, "stiff.yaml", {"controller.obstacle={k: 0.0001, R: 0.3, r: 0.05}"}))));
}

// A robot at rest at clearance 0.5 m from a box face (R_o 0.6 m) in a static region: scaled
// [3, 1] the barrier's loop gain along the face normal is 9 times M_hat U''(c) dt / M = 0.115.
std::string StretchedRegionScene(const std::string& scale) {
  return "name: stretched\ndim: 2\nduration: 1.0\ndt: 0.001\nrobots:\n"
         "  layout: {type: list, positions: [[0.0, 0.0]]}\n  radius: 0.1\n  mass: 1.0\n"
         "  damping: 1.0\n"
         "region:\n  rows: [{shape: ellipse, semi_axes: [2.0, 2.0]}]\n"
         "  motion: {scale: " +
         scale +
         "}\n"
         "obstacles:\n  - {shape: box, center: [1.1, 0.0], half_extents: [0.5, 2.0], rotation: "
         "0.0}\n"
         "controller: {theta_hat0: [1.0, 1.0], obstacle: {k: 0.5, R: 0.6, r: 0.25}}\n";
}

std::string StiffnessWarning(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings)
    if (w.find("obstacle barrier stiffness") != std::string::npos) return w;
  return "";
}

TEST(ObstacleScenes, ARegionStretchedAcrossAnObstacleIsWarnedOfWithItsStiffness) {
  const std::string stretched = StiffnessWarning(
      SceneWarnings(LoadSceneString(StretchedRegionScene("[3.0, 1.0]"), "stretched.yaml")));
  EXPECT_NE(stretched.find("= 1.03 at its start clearance 0.5 m"), std::string::npos) << stretched;
  EXPECT_NE(stretched.find("0.115 without the region's stretch"), std::string::npos) << stretched;
  // unscaled: no warning
  EXPECT_EQ(StiffnessWarning(SceneWarnings(
                LoadSceneString(StretchedRegionScene("[1.0, 1.0]"), "stretched.yaml"))),
            "");
  // stretched along the face: not stiff at the start, but the bound over the run (any face
  // direction) is the largest stretch sigma_max(Abar)^2 = 9
  const std::string along = StiffnessWarning(
      SceneWarnings(LoadSceneString(StretchedRegionScene("[1.0, 3.0]"), "stretched.yaml")));
  EXPECT_EQ(along.find("at its start clearance 0.5 m ("), std::string::npos) << along;
  EXPECT_NE(along.find("can reach 1.03 when the region stretches to sigma_max(Abar)^2 = 9"),
            std::string::npos)
      << along;
  // stretching later in the run: bounded by the largest sigma_max(Abar)^2 over the duration
  const std::string later = StiffnessWarning(SceneWarnings(LoadSceneString(
      StretchedRegionScene("[{smooth_step: {from: 1.0, to: 3.0, t0: 0.2, t1: 0.8}}, 1.0]"),
      "stretched.yaml")));
  EXPECT_NE(later.find("can reach 1.03 when the region stretches to sigma_max(Abar)^2 = 9"),
            std::string::npos)
      << later;
  // the warned case does go wrong: the robot is flung (without the stretch it is not)
  const RunSummary flung =
      RunScene(LoadSceneString(StretchedRegionScene("[3.0, 1.0]"), "stretched.yaml"));
  const RunSummary held =
      RunScene(LoadSceneString(StretchedRegionScene("[1.0, 1.0]"), "stretched.yaml"));
  EXPECT_GT(flung.peak_tau_norm, 1e4);
  EXPECT_LT(held.peak_tau_norm, 100.0);
}

/// A bipyramid over a hexagon of radius 1 m (bottom apex at z = -1 m, top apex at z = top) as an
/// OBJ file; top < 0 pushes the top apex in, a dent.
std::string WriteBipyramid(const std::string& name, double top) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
  std::ofstream out(path);
  for (int k = 0; k < 6; ++k)
    out << "v " << std::cos(std::numbers::pi * k / 3.0) << " "
        << std::sin(std::numbers::pi * k / 3.0) << " 0\n";
  out << "v 0 0 -1\nv 0 0 " << top << "\n";
  for (int k = 0; k < 6; ++k) {
    const int a = k + 1, b = (k + 1) % 6 + 1;
    out << "f " << a << " " << b << " 8\nf " << b << " " << a << " 7\n";
  }
  return path.string();
}

/// One robot dragged by a small region across the top of the mesh at a height within R_o.
std::string AcrossTheMeshScene(const std::string& mesh_file) {
  return "name: across\ndim: 3\nduration: 6.0\ndt: 0.001\nrobots:\n"
         "  layout: {type: list, positions: [[-1.5, 0.0, 1.2]]}\n  radius: 0.1\n  mass: 1.0\n"
         "  damping: 1.0\n"
         "region:\n  rows: [{shape: ellipsoid, semi_axes: [0.3, 0.3, 0.3]}]\n"
         "  motion: {origin: [{ramp: {initial: -1.5, rate: 0.5}}, 0.0, 1.2]}\n"
         "obstacles:\n  - shape: mesh\n    file: " +
         mesh_file +
         "\ncontroller: {theta_hat0: [1.0, 1.0], obstacle: {k: 0.5, R: 0.8, r: 0.25}}\n";
}

TEST(ObstacleScenes, AConcaveMeshIsRefusedAtLoadNamingAReflexEdge) {
  const std::string dented = WriteBipyramid("regiontrack_obstacle_scenes_dented.obj", -0.4);
  try {
    LoadSceneString(AcrossTheMeshScene(dented), "across.yaml");
    FAIL() << "a concave mesh was accepted";
  } catch (const SceneError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.line, 15) << what;  // the file key
    EXPECT_GT(e.column, 0) << what;
    EXPECT_NE(what.find("across.yaml:15:"), std::string::npos) << what;
    EXPECT_NE(what.find("is not convex: the edge ("), std::string::npos) << what;
    EXPECT_NE(what.find("is reflex"), std::string::npos) << what;
  }
}

TEST(ObstacleScenes, TheSmoothObstaclePotentialRemovesTheBarriersInputJumps) {
  const std::vector<std::string> smooth_pair_and_region = {
      "controller.collision_potential=smooth", "controller.region_smoothing=cubic_blend"};
  std::vector<std::string> all_smooth = smooth_pair_and_region;
  all_smooth.push_back("controller.obstacle.potential=smooth");
  const Scene before_scene = LoadShipped("corridor2d", smooth_pair_and_region);
  const Scene after_scene = LoadShipped("corridor2d", all_smooth);
  EXPECT_EQ(after_scene.controller.obstacles.gains.potential, ObstaclePotentialKind::kSmooth);
  EXPECT_EQ(after_scene.controller.obstacles.gains.smoothing_width, 0.05);
  const RunSummary before = RunScene(before_scene);
  const RunSummary after = RunScene(after_scene);
  EXPECT_GT(before.tau_jump_steps, 0);
  EXPECT_GT(before.peak_tau_jump, 5.0);
  EXPECT_EQ(after.tau_jump_steps, 0);
  EXPECT_LT(after.peak_tau_jump, 1.0);
  EXPECT_TRUE(after.success) << after.failure_reason.value_or("");
  ExpectClearOfObstacles(after_scene, after);
  // the resolved scene names the option only when it is on
  EXPECT_NE(after_scene.resolved_yaml.find("r: 0.25, potential: smooth, smoothing_width: 0.05}"),
            std::string::npos);
  EXPECT_NE(before_scene.resolved_yaml.find("obstacle: {k: 0.5, R: 0.6, r: 0.25}"),
            std::string::npos);
}

TEST(ObstacleScenes, BadObstaclePotentialValuesAreRefusedWithTheirPlace) {
  for (const std::string bad :
       {"controller.obstacle.potential=cubic", "controller.obstacle.smoothing_width=0",
        "controller.obstacle.smoothing_width=-0.1"}) {
    try {
      LoadShipped("corridor2d", {bad});
      ADD_FAILURE() << bad << " was accepted";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("controller.obstacle."), std::string::npos) << e.what();
    }
  }
}

TEST(ObstacleScenes, SqueezeHoldsRobotsOutOfTheRegionAndSeparatesTheControllers) {
  struct Outcome {
    double max_row = -1e300, peak_tau = 0.0;
  };
  auto run = [](const std::string& kind) {
    const Scene scene = LoadShipped("squeeze2d", {"controller.type=" + kind});
    Outcome out;
    Simulation sim(scene);
    while (sim.step_index() < scene.steps() && sim.Step()) {
      out.max_row = std::max(out.max_row, sim.metrics().max_row);
      out.peak_tau = std::max(out.peak_tau, sim.metrics().max_tau);
    }
    EXPECT_EQ(sim.step_index(), scene.steps()) << kind;
    const RunSummary s = RunScene(scene);
    EXPECT_TRUE(s.success) << kind << ": " << s.failure_reason.value_or("");
    ExpectClearOfObstacles(scene, s);
    EXPECT_EQ(s.final_n_inside, scene.n_robots()) << kind;
    return out;
  };
  const Outcome proposed = run("proposed"), conventional = run("conventional");
  // the region potential is active: robots held well outside (corridor2d stays below 0.06)
  EXPECT_GT(proposed.max_row, 0.5);
  EXPECT_GT(conventional.max_row, 0.5);
  // and the laws differ: ln cosh against the quadratic
  EXPECT_GT(std::abs(proposed.max_row - conventional.max_row), 0.01);
  EXPECT_GT(std::abs(proposed.peak_tau - conventional.peak_tau), 0.1 * proposed.peak_tau);
}

}  // namespace
}  // namespace rt
