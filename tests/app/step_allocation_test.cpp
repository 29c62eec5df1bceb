// No heap allocation in Simulation::Step after the first step: a counting global operator new
// over 100 steps of paper2d (one thread) and of a 2,000-robot scene on the parallel path (the
// pool's loops and the monitor overlapping the physics step).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>

#include "app/sim/simulation.h"
#include "scenes/scene_loader.h"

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

}  // namespace
}  // namespace rt
