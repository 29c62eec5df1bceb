// The closed loop in process: determinism, the step's bookkeeping, and safety stops.
#include "app/sim/simulation.h"

#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>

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

// A small run with threads > 1 keeps its loops serial and checks the separation on the second
// core from the step's start (or on the caller's thread when the worker has not begun): the
// same trajectories, monitor figures and verdict as one thread, also with check_every > 1.
TEST(Simulation, MonitorsOnTheSecondCoreAreBitIdentical) {
  for (const char* check_every : {"monitor.check_every=1", "monitor.check_every=3"}) {
    SCOPED_TRACE(check_every);
    const Scene scene = LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml",
                                      {"duration=1.5", check_every});
    std::vector<uint64_t> hashes;
    std::vector<RunSummary> summaries;
    for (int threads : {1, 2}) {
      StateHash hash;
      SimulationOptions options;
      options.threads = threads;  // 2: loops serial (49 < parallel_min_robots), monitors overlapped
      summaries.push_back(RunScene(scene, {&hash}, options));
      ASSERT_TRUE(summaries.back().completed);
      hashes.push_back(hash.hash);
    }
    EXPECT_EQ(hashes[0], hashes[1]);
    EXPECT_EQ(summaries[0].min_sep_T, summaries[1].min_sep_T);
    EXPECT_EQ(summaries[0].min_clearance_world, summaries[1].min_clearance_world);
    EXPECT_EQ(summaries[0].min_clearance_exact, summaries[1].min_clearance_exact);
    EXPECT_EQ(summaries[0].collision_steps, summaries[1].collision_steps);
    EXPECT_EQ(summaries[0].success, summaries[1].success);
    EXPECT_GT(summaries[1].stage_seconds[static_cast<int>(Stage::kMonitors)], 0.0);
  }
}

// Whichever monitor part the worker begins with (the longer one, the world part, the T-space
// part), with the loops serial (the worker from the step's start, alongside the disturbances)
// and split (the worker after the loops): the same trajectories and monitor figures as one
// thread. On forest2d the world part includes the obstacle monitor.
TEST(Simulation, MonitorPartsInEitherOrderAreBitIdentical) {
  using Order = SimulationOptions::MonitorOrder;
  for (const char* name : {"paper2d", "forest2d"}) {
    SCOPED_TRACE(name);
    const Scene scene = LoadSceneFile(
        std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name + ".yaml", {"duration=0.5"});
    StateHash reference_hash;
    SimulationOptions one_thread;
    one_thread.threads = 1;
    const RunSummary reference = RunScene(scene, {&reference_hash}, one_thread);
    ASSERT_TRUE(reference.completed);
    for (const int parallel_min_robots : {1, 2000})
      for (const Order order : {Order::kLongerFirst, Order::kWorldFirst, Order::kTSpaceFirst}) {
        SCOPED_TRACE(::testing::Message() << "parallel_min_robots " << parallel_min_robots
                                          << ", order " << static_cast<int>(order));
        StateHash hash;
        SimulationOptions options;
        options.threads = 2;
        options.parallel_min_robots = parallel_min_robots;
        options.monitor_order = order;
        const RunSummary s = RunScene(scene, {&hash}, options);
        ASSERT_TRUE(s.completed);
        EXPECT_EQ(hash.hash, reference_hash.hash);
        EXPECT_EQ(s.min_sep_T, reference.min_sep_T);
        EXPECT_EQ(s.min_clearance_world, reference.min_clearance_world);
        EXPECT_EQ(s.min_clearance_exact, reference.min_clearance_exact);
        EXPECT_EQ(s.min_clearance_obstacles, reference.min_clearance_obstacles);
        EXPECT_EQ(s.collision_steps, reference.collision_steps);
        EXPECT_EQ(s.success, reference.success);
      }
  }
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

// positions() and velocities() are the state the step started from (what its controller
// saw), current_positions() the state after it; a step stopped before the physics (a
// non-finite input norm) leaves both at the step's start.
TEST(Simulation, PositionsAreTheStepStartAlsoWhenAStepStopsEarly) {
  const Scene scene = Smoke({"duration=0.05"});
  Simulation sim(scene);
  std::vector<Vec3> before = sim.current_positions(), velocities = sim.current_velocities();
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(sim.Step());
    for (int i = 0; i < scene.n_robots(); ++i) {
      ASSERT_TRUE(sim.positions()[i] == before[i]) << "step " << k << " robot " << i;
      ASSERT_TRUE(sim.velocities()[i] == velocities[i]) << "step " << k << " robot " << i;
    }
    EXPECT_FALSE(sim.current_positions()[0] == before[0]);  // the robots move
    before = sim.current_positions();
    velocities = sim.current_velocities();
  }
  // finite entries whose norm overflows: the metrics' non-finite stop, before the physics
  std::vector<Vec3> tau(scene.n_robots(), Vec3::Zero());
  tau[1] = Vec3(1e308, 1e308, 0.0);
  EXPECT_FALSE(sim.Step(tau));
  ASSERT_TRUE(sim.stop_reason().has_value());
  EXPECT_NE(sim.stop_reason()->find("non-finite"), std::string::npos) << *sim.stop_reason();
  for (int i = 0; i < scene.n_robots(); ++i) {
    EXPECT_TRUE(sim.positions()[i] == before[i]) << i;
    EXPECT_TRUE(sim.current_positions()[i] == before[i]) << i;
    EXPECT_TRUE(sim.velocities()[i] == velocities[i]) << i;
  }
}

Scene Paper2d(const std::vector<std::string>& overrides = {}) {
  return LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml", overrides);
}

/// Everything a step leaves behind, bit for bit: state, input, estimates, metrics.
uint64_t StepHash(const Simulation& sim) {
  StateHash h;
  h.OnStep(sim);
  uint64_t bits[6];
  const StepMetrics& m = sim.metrics();
  const double more[6] = {m.max_tau, m.mean_tau,  m.max_row,
                          m.max_s,   m.max_dzeta, m.adaptation_step_ratio};
  std::memcpy(bits, more, sizeof bits);
  uint64_t hash = h.hash;
  for (uint64_t b : bits) hash = (hash ^ b) * 1099511628211ULL;
  const ControllerData& c = sim.controller();
  for (size_t i = 0; i < c.theta_hat.size(); ++i) {
    const double est[4] = {c.theta_hat[i][0], c.theta_hat[i][1], c.beta_hat[i], c.delta[i]};
    uint64_t e[4];
    std::memcpy(e, est, sizeof e);
    for (uint64_t b : e) hash = (hash ^ b) * 1099511628211ULL;
  }
  return hash;
}

// Step() is Step(ComputeControl()) bit for bit, adaptive estimates included, and
// ComputeControl() advances nothing.
TEST(Simulation, ApplyingComputeControlReproducesStepBitForBit) {
  for (const char* controller : {"proposed", "conventional"}) {
    const Scene scene = Paper2d({"duration=0.5", std::string("controller.type=") + controller});
    Simulation builtin(scene), external(scene);
    for (long k = 0; k < scene.steps(); ++k) {
      const double t = external.time();
      const std::vector<Vec3> first = external.ComputeControl();
      const std::vector<Vec3>& second = external.ComputeControl();  // idempotent
      ASSERT_EQ(first.size(), second.size());
      for (size_t i = 0; i < first.size(); ++i) ASSERT_TRUE(first[i] == second[i]);
      ASSERT_EQ(external.time(), t);  // nothing advanced
      ASSERT_TRUE(builtin.Step());
      ASSERT_TRUE(external.Step(first));
      ASSERT_EQ(StepHash(builtin), StepHash(external)) << controller << " step " << k;
      for (size_t i = 0; i < first.size(); ++i)
        ASSERT_TRUE(builtin.applied_input()[i] == external.applied_input()[i]);
    }
  }
}

// An external input drives the plant; the built-in law's estimates still advance with the
// measured state (documented in simulation.h).
TEST(Simulation, ExternalInputDrivesThePlantAndTheEstimatesFollowTheState) {
  const Scene scene = Smoke({"duration=0.2"});
  Simulation sim(scene);
  const std::vector<Vec3> push(scene.n_robots(), Vec3(2.0, 0.0, 0.0));
  const Vec2 theta0 = sim.controller().theta_hat[0];
  for (long k = 0; k < scene.steps(); ++k) ASSERT_TRUE(sim.Step(push));
  EXPECT_EQ(sim.metrics().max_tau, 2.0);  // the metrics describe the applied input
  EXPECT_TRUE(sim.applied_input()[1] == push[1]);
  EXPECT_NE(sim.controller().theta_hat[0], theta0);
  // a constant push against damping: every robot moved in +x from its start
  for (int i = 0; i < scene.n_robots(); ++i)
    EXPECT_GT(sim.velocities()[i].x(), scene.robots[i].velocity.x()) << i;
}

TEST(Simulation, ExternalInputIsValidatedNamingTheRobot) {
  const Scene scene = Smoke();
  Simulation sim(scene);
  std::vector<Vec3> tau(scene.n_robots(), Vec3::Zero());
  tau[2].y() = std::numeric_limits<double>::quiet_NaN();
  try {
    sim.Step(tau);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("robot 2"), std::string::npos) << e.what();
  }
  tau.pop_back();
  EXPECT_THROW(sim.Step(tau), std::invalid_argument);
  EXPECT_EQ(sim.step_index(), 0);  // nothing advanced
}

// A Simulation owns its scene, so one built from a temporary cannot dangle (ASan build:
// `cmake --preset debug-asan`); the observers that keep a `const Scene&` refuse temporaries
// (tests/app/lifetime_test.cpp).
TEST(Simulation, OwnsItsSceneSoATemporaryIsSafe) {
  static_assert(std::is_constructible_v<Simulation, Scene&&>);
  Simulation sim(Smoke({"duration=0.05"}));
  for (long k = 0; k < 50; ++k) ASSERT_TRUE(sim.Step());
  EXPECT_EQ(sim.scene().name, Smoke().name);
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
