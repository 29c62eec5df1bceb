// Benchmarks of physics/: one Bullet step and one separation check for N robots on a 2D grid
// (spacing 3 radii, so neighbours are one radius apart and never touch).
//   build-physics/tests/physics/physics_benchmark
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "physics/bullet_world.h"
#include "physics/separation_monitor.h"

namespace rt {
namespace {

constexpr double kRadius = 0.5;

// N robot centres on a square-ish grid with spacing 3 r (or `spacing`, m), z = 0.
std::vector<Vec3> Grid(int n, double spacing = 3.0 * kRadius) {
  const int columns = static_cast<int>(std::ceil(std::sqrt(n)));
  std::vector<Vec3> centres;
  for (int i = 0; i < n; ++i) {
    centres.emplace_back(spacing * (i % columns), spacing * (i / columns), 0.0);
  }
  return centres;
}

// Bullet step with the app's call sequence (ReadState, ApplyForces, Step). Each robot is held
// by a spring to its grid point with a small random initial velocity, so every body moves (the
// broadphase updates every AABB) and stays well clear of its neighbours.
void BulletStep(benchmark::State& state, bool contacts) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Vec3> home = Grid(n);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::vector<PhysicsRobot> robots;
  for (const Vec3& c : home) robots.push_back({c, Vec3(u(rng), u(rng), 0.0), kRadius, 1.0});
  BulletWorld world({.dim = 2, .dt = 1e-3, .contacts = contacts}, robots);
  std::vector<Vec3> x(n), v(n), f(n);
  for (auto _ : state) {
    world.ReadState(x, v);
    for (int i = 0; i < n; ++i) f[i] = -4.0 * (x[i] - home[i]) - 0.1 * v[i];
    world.ApplyForces(f);
    world.Step();
  }
  world.ReadState(x, v);
  benchmark::DoNotOptimize(x.data());
  state.SetItemsProcessed(state.iterations() * n);
}
void BM_BulletStep(benchmark::State& state) { BulletStep(state, true); }
void BM_BulletStepNoContacts(benchmark::State& state) { BulletStep(state, false); }

// Separation check of the same grid, jittered differently on alternate calls so that the tree
// is refitted every time. margin = 2 r: grid neighbours (clearance r) are measured exactly.
void SeparationCheck(benchmark::State& state, double radius) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Vec3> home = Grid(n);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<Vec3> a = home, b = home;
  for (int i = 0; i < n; ++i) {
    a[i] += Vec3(u(rng), u(rng), 0.0);
    b[i] += Vec3(u(rng), u(rng), 0.0);
  }
  const std::vector<double> radii(n, radius);
  SeparationMonitor monitor(radii, 2.0 * kRadius);
  bool flip = false;
  for (auto _ : state) {
    SeparationReport r = monitor.Check(flip ? a : b);
    benchmark::DoNotOptimize(r);
    flip = !flip;
  }
  state.SetItemsProcessed(state.iterations() * n);
}
void BM_SeparationCheck(benchmark::State& state) { SeparationCheck(state, kRadius); }
// the T-space check: points (radius 0)
void BM_SeparationCheckPoints(benchmark::State& state) { SeparationCheck(state, 0.0); }

// The two checks of step_benchmark's grid (100 x 100 at spacing 0.45, tools/bench/grid10k.yaml)
// at its start: the world check (radius 0.1, margin one diameter: no candidate pair) and the
// T-space check (points, margin R = 0.5: 39,402 candidates, 19,800 within reach), shifted a
// little on every call so that the tree is refitted.
void StepGridCheck(benchmark::State& state, double radius, double margin) {
  std::vector<Vec3> x = Grid(10000, 0.45);
  const std::vector<double> radii(x.size(), radius);
  SeparationMonitor monitor(radii, margin);
  for (auto _ : state) {
    for (Vec3& p : x) p.x() += 1e-5;
    SeparationReport r = monitor.Check(x);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(x.size()));
}
void BM_StepGridWorldCheck(benchmark::State& state) { StepGridCheck(state, 0.1, 0.2); }
void BM_StepGridTSpaceCheck(benchmark::State& state) { StepGridCheck(state, 0.0, 0.5); }
BENCHMARK(BM_StepGridWorldCheck)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StepGridTSpaceCheck)->Unit(benchmark::kMillisecond);

BENCHMARK(BM_BulletStep)->Arg(49)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BulletStepNoContacts)->Arg(49)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SeparationCheck)->Arg(49)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SeparationCheckPoints)->Arg(49)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rt

BENCHMARK_MAIN();
