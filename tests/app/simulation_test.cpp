// The closed loop in process: determinism, the step's bookkeeping, and safety stops.
#include "app/sim/simulation.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "scenes/scene_loader.h"

namespace rt {
namespace {

Scene Smoke(const std::vector<std::string>& overrides = {}) {
  return LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/smoke.yaml", overrides);
}

/// Records every robot's state bit for bit.
class StateHash : public RunObserver {
 public:
  void OnStep(const Simulation& sim) override {
    for (const Vec3& x : sim.positions()) Mix(x);
    for (const Vec3& v : sim.velocities()) Mix(v);
    for (const Vec3& tau : sim.controller().tau) Mix(tau);
    const StepMetrics& m = sim.metrics();
    Mix(Vec3(m.min_sep_T, m.min_clearance_world, m.max_violation));
  }
  uint64_t hash = 1469598103934665603ULL;

 private:
  void Mix(const Vec3& v) {
    for (int k = 0; k < 3; ++k) {
      uint64_t bits;
      std::memcpy(&bits, &v[k], sizeof bits);
      hash = (hash ^ bits) * 1099511628211ULL;
    }
  }
};

TEST(Simulation, SameSceneAndSeedGiveBitIdenticalRuns) {
  const Scene scene = Smoke();
  StateHash a, b;
  const RunSummary sa = RunScene(scene, {&a});
  const RunSummary sb = RunScene(scene, {&b});
  EXPECT_EQ(a.hash, b.hash);
  EXPECT_EQ(sa.peak_tau_norm, sb.peak_tau_norm);
  EXPECT_EQ(sa.min_sep_T, sb.min_sep_T);
  EXPECT_EQ(sa.final_max_s, sb.final_max_s);
  // a different seed draws different damping and disturbance phases
  StateHash c;
  RunScene(Smoke({"seed=99"}), {&c});
  EXPECT_NE(a.hash, c.hash);
}

// The same scene gives bit-identical trajectories and monitor figures whatever the thread
// count (the parallel loops write disjoint per-robot entries, reductions run in index order,
// and the separation monitor overlapping the physics step reads a snapshot).
TEST(Simulation, BitIdenticalWhateverTheThreadCount) {
  const Scene scene =
      LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml", {"duration=1.5"});
  std::vector<uint64_t> hashes;
  std::vector<double> min_sep;
  for (int threads : {1, 2, 3}) {
    StateHash hash;
    SimulationOptions options;
    options.threads = threads;
    options.parallel_min_robots = 1;  // force the parallel path even for 49 robots
    const RunSummary s = RunScene(scene, {&hash}, options);
    ASSERT_TRUE(s.completed);
    hashes.push_back(hash.hash);
    min_sep.push_back(s.min_sep_T);
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_EQ(hashes[0], hashes[2]);
  EXPECT_EQ(min_sep[0], min_sep[1]);
  EXPECT_EQ(min_sep[0], min_sep[2]);
}

TEST(Simulation, StepsAdvanceTimeExactlyAndMetricsDescribeTheStepStart) {
  const Scene scene = Smoke({"duration=0.01"});
  Simulation sim(scene);
  for (long k = 0; k < scene.steps(); ++k) {
    ASSERT_TRUE(sim.Step());
    EXPECT_TRUE(sim.step_metrics_fresh());
    EXPECT_EQ(sim.metrics().time, static_cast<double>(k) * scene.dt);
    EXPECT_EQ(sim.time(), static_cast<double>(k + 1) * scene.dt);
  }
  // the controller's input is what the metrics report
  double max_tau = 0.0;
  for (const Vec3& tau : sim.controller().tau) max_tau = std::max(max_tau, tau.norm());
  EXPECT_EQ(sim.metrics().max_tau, max_tau);
}

TEST(Simulation, SmokeSceneSucceeds) {
  const RunSummary s = RunScene(Smoke());
  EXPECT_TRUE(s.success) << s.failure_reason.value_or("");
  EXPECT_GT(s.min_sep_T, s.safe_distance_r);
  EXPECT_EQ(s.collision_steps, 0);
}

// A step that jumps the collision barrier must stop the run with the reason, never integrate
// through the violation.
TEST(Simulation, JumpingTheBarrierStopsTheRunWithAReason) {
  // two robots just outside R of each other, pulled together at 10 m/s: one step of 25 ms
  // closes 0.5 m, more than the barrier band R - r = 0.3
  const Scene scene = LoadSceneString(R"(
name: jump
dim: 2
duration: 5.0
dt: 0.025
robots:
  layout: {type: list, positions: [[-0.35, 0.0], [0.35, 0.0]]}
  radius: 0.05
  mass: 1.0
  damping: 0.0
physics: {contacts: false}
region:
  rows: [{shape: ellipse, semi_axes: [0.1, 0.1]}]
controller: {k_g: 1.0, alpha: 1.0, k_p: 0.01, R: 0.6, r: 0.3, k_s: 40.0}
)",
                                      "jump.yaml");
  const RunSummary s = RunScene(scene);
  EXPECT_FALSE(s.completed);
  EXPECT_FALSE(s.success);
  ASSERT_TRUE(s.failure_reason.has_value());
  EXPECT_NE(s.failure_reason->find("safe distance"), std::string::npos) << *s.failure_reason;
}

}  // namespace
}  // namespace rt
