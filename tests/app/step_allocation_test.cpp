// No heap allocation in Simulation::Step after the first step: a counting global operator new
// over 100 steps of paper2d (one thread), of a 2,000-robot scene on the parallel path (the
// pool's loops and the monitor overlapping the physics step), and of obstacle scenes in 2D
// (sphere, box, capsule, polygon, static and moving) and 3D (sphere, box, capsule, a static and
// a moving, tumbling mesh) with robots within the barrier's reach, so that the controller's
// obstacle terms and the FCL obstacle monitor measure pairs at every step (the monitors on the
// second core, where a mesh query's first call on that thread may come in a counted step).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>

#include "app/sim/simulation.h"
#include "physics/obstacle_monitor.h"
#include "scenes/scene_loader.h"
#include "tests/app/obstacle_test_scenes.h"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace rt {
namespace {

/// operator new calls over `steps` steps after the first one.
long AllocationsOverSteps(Simulation& sim, int steps) {
  EXPECT_TRUE(sim.Step());  // the first step may size scratch storage
  allocations = 0;
  counting = true;
  bool ok = true;
  for (int k = 0; k < steps && ok; ++k) ok = sim.Step();
  counting = false;
  EXPECT_TRUE(ok) << sim.stop_reason().value_or("");
  return allocations.load();
}

TEST(StepAllocation, CounterSeesAnAllocation) {
  // the counter itself works (else the zero below would prove nothing)
  allocations = 0;
  counting = true;
  auto* p = new std::string(100, 'x');
  counting = false;
  delete p;
  EXPECT_GE(allocations.load(), 1);
}

TEST(StepAllocation, Paper2dStepsAllocateNothing) {
  const Scene scene =
      LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml", {});
  Simulation sim(scene);
  EXPECT_EQ(AllocationsOverSteps(sim, 100), 0);
}

TEST(StepAllocation, ExternalInputStepsAllocateNothing) {
  const Scene scene =
      LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml", {});
  Simulation sim(scene);
  ASSERT_TRUE(sim.Step());
  allocations = 0;
  counting = true;
  for (int k = 0; k < 100; ++k) {
    const std::vector<Vec3>& tau = sim.ComputeControl();
    ASSERT_TRUE(sim.Step(tau));
  }
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
}

TEST(StepAllocation, ParallelStepsOf2000RobotsAllocateNothing) {
  // 45 x 45 grid at spacing 0.45 (neighbours inside R) next to a moving, rotating ellipse
  const std::string yaml =
      "name: grid2025\ndim: 2\nduration: 10.0\ndt: 0.001\nrobots:\n"
      "  layout: {type: grid, counts: [45, 45], spacing: 0.45, center: [0.0, 0.0]}\n"
      "  radius: 0.1\n  mass: {uniform: [1.0, 2.0]}\n  damping: {uniform: [0.5, 1.5]}\n"
      "region:\n  rows: [{shape: ellipse, semi_axes: [10.0, 10.0], center: [10.0, 0.0]}]\n"
      "  motion: {origin: [{ramp: {initial: 0.0, rate: 0.3}}, 0.0], "
      "rotation: {ramp: {initial: 0.0, rate: 0.05}}}\n"
      "controller: {k_g: 8.0, alpha: 2.0, k_p: 0.5, R: 0.5, r: 0.25, k_s: 10.0, k_theta: 0.05}\n"
      "disturbance: {type: sinusoid, bound: 0.5, frequencies_hz: [0.2, 0.5]}\n";
  const Scene scene = LoadSceneString(yaml, "grid2025.yaml");
  ASSERT_GE(scene.n_robots(), 2000);
  SimulationOptions options;
  options.threads = 2;  // the parallel path, whatever the machine
  Simulation sim(scene, options);
  EXPECT_EQ(AllocationsOverSteps(sim, 100), 0);
}

/// 100 steps of an obstacle scene allocate nothing, and the obstacle check measured pairs.
void ExpectObstacleStepsAllocateNothing(const std::string& yaml, const std::string& name) {
  const Scene scene =
      LoadSceneString(yaml, std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name);
  ASSERT_FALSE(scene.controller.obstacles.empty());
  // two threads whatever the machine: the monitors (the obstacle monitor's mesh queries
  // included) on the worker, whose first call may come in a counted step
  SimulationOptions options;
  options.threads = 2;
  Simulation sim(scene, options);
  EXPECT_EQ(AllocationsOverSteps(sim, 100), 0);
  // the pairs were really measured: by FCL and by the controller, within the sensing reach
  const double R = scene.controller.obstacles.gains.R;
  EXPECT_LT(sim.metrics().min_clearance_obstacles, R);
  EXPECT_LT(sim.metrics().min_clearance_obstacles_controller, R);
  EXPECT_GT(sim.metrics().min_clearance_obstacles, scene.controller.obstacles.gains.r);
}

using test::kObstacleGains;

TEST(StepAllocation, Obstacle2dStepsAllocateNothing) {
  // 3 x 3 robots at spacing 0.8, each obstacle about 0.5 m from the nearest one
  const std::string yaml =
      "name: alloc2d\ndim: 2\nduration: 1.0\ndt: 0.001\nrobots:\n"
      "  layout: {type: grid, counts: [3, 3], spacing: 0.8, center: [0.0, 0.0]}\n"
      "  radius: 0.1\n  mass: 1.5\n  damping: 1.0\n"
      "region:\n  rows: [{shape: ellipse, semi_axes: [3.0, 3.0]}]\n"
      "obstacles:\n"
      "  - {shape: sphere, center: [2.0, 0.0], radius: 0.6}\n"
      "  - {shape: sphere, center: [0.0, 2.0], radius: 0.6,\n"
      "     motion: {origin: [{ramp: {initial: 0.0, rate: 0.05}}, 0.0]}}\n"
      "  - {shape: box, center: [-1.9, 0.0], half_extents: [0.5, 0.5], rotation: 0.1}\n"
      "  - {shape: capsule, from: [-1.0, -1.6], to: [1.0, -1.6], radius: 0.2,\n"
      "     motion: {rotation: {ramp: {initial: 0.0, rate: 0.02}}}}\n"
      "  - {shape: polygon, vertices: [[1.2, 1.2], [2.2, 1.2], [1.7, 2.2]]}\n" +
      std::string(kObstacleGains);
  ExpectObstacleStepsAllocateNothing(yaml, "alloc2d.yaml");
}

TEST(StepAllocation, Obstacle3dStepsWithMeshesAllocateNothing) {
  // test::Obstacles3dScene: two rocks (one static, one moving and tumbling), a sphere, a box and
  // a capsule, each about 0.5 m from the nearest of 27 robots
  const std::string yaml = test::Obstacles3dScene("alloc3d", 1.0);
  ExpectObstacleStepsAllocateNothing(yaml, "alloc3d.yaml");
}

// The mesh query's contract (core/triangle_mesh.h: no allocation, concurrent const calls):
// also a thread's first call allocates nothing (a per-thread probe made on first use did, so a
// worker's first monitor step allocated, or not, depending on which thread ran step 1).
TEST(StepAllocation, MeshQueryOnANewThreadAllocatesNothing) {
  const std::string yaml =
      "name: mesh\ndim: 3\nduration: 0.1\ndt: 0.001\nrobots:\n"
      "  layout: {type: list, positions: [[0.0, 0.0, 0.0]]}\n  radius: 0.1\n  mass: 1.0\n"
      "region:\n  rows: [{shape: ellipsoid, semi_axes: [4.0, 4.0, 4.0]}]\n"
      "obstacles:\n  - shape: mesh\n    file: meshes/rock.obj\n    motion: {origin: [2.4, 0.0, "
      "0.0]}\n" +
      std::string(kObstacleGains);
  const Scene scene =
      LoadSceneString(yaml, std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/mesh.yaml");
  const TriangleMesh* mesh = scene.controller.obstacles.obstacles.at(0).mesh->Triangles();
  ASSERT_NE(mesh, nullptr);
  const FclNearestTriangle search(*mesh);
  for (int round = 0; round < 3; ++round) {
    long counted = -1;
    int face = -1;
    std::thread([&] {
      allocations = 0;
      counting = true;
      search.SurfaceDistance(Vec3(0.3 * round, 1.0, 0.5), face);
      counting = false;
      counted = allocations.load();
    }).join();
    EXPECT_EQ(counted, 0) << "round " << round;
    EXPECT_GE(face, 0);
  }
}

}  // namespace
}  // namespace rt
