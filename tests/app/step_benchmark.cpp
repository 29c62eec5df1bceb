// Whole closed-loop step (controller + Bullet + FCL monitor) and the controller stage alone,
// for N = 49, 1,000 and 10,000 robots on a 2D grid next to a large region.
//   build/tests/app/step_benchmark --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "app/sim/simulation.h"
#include "scenes/scene_loader.h"

namespace rt {
namespace {

/// A grid of n robots at spacing 0.45 (inside the sensing radius R = 0.5, outside r = 0.25,
/// so every robot has neighbours) half inside an ellipse region that moves and rotates.
Scene GridScene(int n) {
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + side - 1) / side;
  const double spacing = 0.45;
  const double half = 0.5 * spacing * side;
  const std::string yaml =
      "name: grid" + std::to_string(n) +
      "\ndim: 2\nduration: 1000.0\ndt: 0.001\nrobots:\n  layout: {type: grid, counts: [" +
      std::to_string(side) + ", " + std::to_string(rows) +
      "], spacing: 0.45, center: [0.0, 0.0]}\n  radius: 0.1\n  mass: {uniform: [1.0, 2.0]}\n"
      "  damping: {uniform: [0.5, 1.5]}\nregion:\n  rows: [{shape: ellipse, semi_axes: [" +
      std::to_string(half) + ", " + std::to_string(half) + "], center: [" + std::to_string(half) +
      ", 0.0]}]\n  motion: {origin: [{ramp: {initial: 0.0, rate: 0.3}}, 0.0], "
      "rotation: {ramp: {initial: 0.0, rate: 0.05}}}\n"
      "controller: {k_g: 8.0, alpha: 2.0, k_p: 0.5, R: 0.5, r: 0.25, k_s: 10.0, k_theta: 0.05}\n"
      "disturbance: {type: sinusoid, bound: 0.5, frequencies_hz: [0.2, 0.5]}\n";
  return LoadSceneString(yaml, "grid.yaml");
}

void BM_WholeStep(benchmark::State& state) {
  const Scene scene = GridScene(static_cast<int>(state.range(0)));
  Simulation sim(scene);
  for (auto _ : state) {
    if (!sim.Step()) state.SkipWithError(sim.stop_reason()->c_str());
  }
  state.counters["robots"] = scene.n_robots();
  state.counters["robot_steps_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * scene.n_robots(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WholeStep)->Arg(49)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// The same with the worker beginning with the world part whatever the parts take (the default
// begins with the longer part).
void BM_WholeStepWorldPartFirst(benchmark::State& state) {
  const Scene scene = GridScene(static_cast<int>(state.range(0)));
  SimulationOptions options;
  options.monitor_order = SimulationOptions::MonitorOrder::kWorldFirst;
  Simulation sim(scene, options);
  for (auto _ : state) {
    if (!sim.Step()) state.SkipWithError(sim.stop_reason()->c_str());
  }
  state.counters["robots"] = scene.n_robots();
}
BENCHMARK(BM_WholeStepWorldPartFirst)->Arg(10000)->Unit(benchmark::kMillisecond);

// Two threads, the loops serial: the monitors and the disturbances on the second core from
// the step's start (what a single run below parallel_min_robots does by default).
void BM_WholeStepMonitorsOverlapped(benchmark::State& state) {
  const Scene scene = GridScene(static_cast<int>(state.range(0)));
  SimulationOptions options;
  options.threads = 2;
  options.overlap_monitors_min_robots = 1;
  Simulation sim(scene, options);
  for (auto _ : state) {
    if (!sim.Step()) state.SkipWithError(sim.stop_reason()->c_str());
  }
  state.counters["robots"] = scene.n_robots();
}
BENCHMARK(BM_WholeStepMonitorsOverlapped)->Arg(49)->Arg(1000)->Unit(benchmark::kMillisecond);

// One thread, everything in order (a study's runs: regiontrack batch sets threads = 1).
void BM_WholeStepOneThread(benchmark::State& state) {
  const Scene scene = GridScene(static_cast<int>(state.range(0)));
  SimulationOptions options;
  options.threads = 1;
  Simulation sim(scene, options);
  for (auto _ : state) {
    if (!sim.Step()) state.SkipWithError(sim.stop_reason()->c_str());
  }
  state.counters["robots"] = scene.n_robots();
}
BENCHMARK(BM_WholeStepOneThread)->Arg(49)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_ControllerOnly(benchmark::State& state) {
  const Scene scene = GridScene(static_cast<int>(state.range(0)));
  const int n = scene.n_robots();
  std::vector<Vec3> x(n), v(n, Vec3::Zero());
  for (int i = 0; i < n; ++i) x[i] = scene.robots[i].position;
  ControllerData data = MakeControllerData(scene.controller);
  double t = 0.0;
  for (auto _ : state) {
    ComputeTrackingTerms(scene.controller, t, x, v, data);
    IntegrateAdaptiveLaws(scene.controller, scene.dt, data);
    ComputeControlInput(scene.controller, data);
    // point masses, semi-implicit Euler
    for (int i = 0; i < n; ++i) {
      v[i] += scene.dt / scene.robots[i].mass * (data.tau[i] - scene.robots[i].damping * v[i]);
      x[i] += scene.dt * v[i];
    }
    t += scene.dt;
    benchmark::DoNotOptimize(data.tau.data());
  }
  state.counters["robots"] = n;
}
BENCHMARK(BM_ControllerOnly)->Arg(49)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// ---- obstacles (docs/obstacles.md) ----

/// The grid scene with `count` (a square number) circles of radius 0.1 m at the centres of grid
/// cells spread evenly over the swarm, each within sensing clearance of four robots.
Scene GridSceneWithObstacles(int n, int count) {
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + side - 1) / side;
  const int per_side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(count))));
  const double spacing = 0.45;
  std::string obstacles = count > 0 ? "obstacles:\n" : "";
  for (int a = 0; a < per_side; ++a)
    for (int b = 0; b < per_side; ++b) {
      const int i = (2 * a + 1) * side / (2 * per_side), j = (2 * b + 1) * rows / (2 * per_side);
      const double x = (i + 0.5 - 0.5 * (side - 1)) * spacing;
      const double y = (j + 0.5 - 0.5 * (rows - 1)) * spacing;
      obstacles += "  - {shape: sphere, center: [" + std::to_string(x) + ", " + std::to_string(y) +
                   "], radius: 0.1}\n";
    }
  Scene base = GridScene(n);
  std::string yaml = base.resolved_yaml + obstacles;
  // a clearance band that fits between the grid's robots (r 0.05 m, R 0.3 m) and a gain small
  // enough for the robots so close to the obstacles not to be flung (this measures cost)
  return LoadSceneString(yaml, "grid_obstacles.yaml",
                         {"controller.obstacle={k: 0.0001, R: 0.3, r: 0.05}"});
}

void BM_WholeStepObstacles(benchmark::State& state) {
  const Scene scene =
      GridSceneWithObstacles(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  Simulation sim(scene);
  for (auto _ : state) {
    if (!sim.Step()) state.SkipWithError(sim.stop_reason()->c_str());
  }
  state.counters["robots"] = scene.n_robots();
  state.counters["obstacles"] = static_cast<double>(scene.controller.obstacles.obstacles.size());
  state.counters["robot_steps_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * scene.n_robots(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WholeStepObstacles)->Args({10000, 100})->Unit(benchmark::kMillisecond);

void BM_TrackingTermsObstacles(benchmark::State& state) {
  const Scene scene =
      GridSceneWithObstacles(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  ControllerModel model = scene.controller;
  if (state.range(1) == 0) model.obstacles = ObstacleField();
  const int n = scene.n_robots();
  std::vector<Vec3> x(n), v(n, Vec3::Zero());
  for (int i = 0; i < n; ++i) x[i] = scene.robots[i].position;
  ControllerData data = MakeControllerData(model);
  for (auto _ : state) {
    ComputeTrackingTerms(model, 0.5, x, v, data);
    benchmark::DoNotOptimize(data.xddot_r.data());
  }
  state.counters["robots"] = n;
}
BENCHMARK(BM_TrackingTermsObstacles)
    ->Args({10000, 0})
    ->Args({10000, 100})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rt

BENCHMARK_MAIN();
