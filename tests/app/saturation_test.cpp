// Actuator limits on a real scene (Bullet, FCL): paper2d, shortened, with robots.max_force below
// the unlimited peak input. The commanded input exceeds the limit, the applied one never does,
// the saturation figures are reported; plain clipping winds beta_hat up where the
// freeze_adaptation variant keeps it below the unlimited run's (docs/saturation.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "app/output/run_outputs.h"
#include "app/sim/simulation.h"
#include "scenes/scene_loader.h"

namespace rt {
namespace {

constexpr double kLimit = 20.0;  // N; the unlimited proposed peak on paper2d is 58 N

Scene LoadPaper2d(std::vector<std::string> overrides) {
  overrides.push_back("duration=12");
  return LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml", overrides);
}

/// Largest estimates and applied input over a run, read from the controller every step.
class EstimateObserver : public RunObserver {
 public:
  void OnStep(const Simulation& sim) override {
    const ControllerData& c = sim.controller();
    for (size_t i = 0; i < c.beta_hat.size(); ++i) {
      max_beta_hat = std::max(max_beta_hat, c.beta_hat[i]);
      const Vec2 truth(sim.scene().robots[i].mass, sim.scene().robots[i].damping);
      max_theta_error = std::max(max_theta_error, (c.theta_hat[i] - truth).norm());
      max_applied = std::max(max_applied, c.tau_applied[i].norm());
      max_commanded = std::max(max_commanded, c.tau[i].norm());
      saturated_steps += c.saturated[i];
    }
  }
  double max_beta_hat = 0.0, max_theta_error = 0.0, max_applied = 0.0, max_commanded = 0.0;
  long saturated_steps = 0;
};

struct Measured {
  RunSummary summary;
  EstimateObserver estimates;
};

Measured RunPaper2d(const std::vector<std::string>& overrides) {
  Measured m;
  const Scene scene = LoadPaper2d(overrides);
  m.summary = RunScene(scene, {&m.estimates});
  const RunSummary& s = m.summary;
  std::printf(
      "%-60s peak tau %.2f applied %.2f saturated %.4f longest %.3f s max beta_hat %.3f "
      "max |theta err| %.3f inside %s min sep %.4f\n",
      (overrides.empty() ? std::string("unlimited") : overrides.back()).c_str(), s.peak_tau_norm,
      s.peak_tau_applied, s.saturated_fraction, s.longest_saturation_s, m.estimates.max_beta_hat,
      m.estimates.max_theta_error,
      s.time_all_inside ? std::to_string(*s.time_all_inside).c_str() : "never", s.min_sep_T);
  return m;
}

// The clipped input's norm never exceeds max_force in floating point: (max_force / |tau|) tau
// can land a few ulps above it. Random directions and magnitudes, limits from 1e-3 to 1e6 N.
TEST(Saturation, ClippedInputNeverExceedsTheLimitByAnUlp) {
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), exponent(-3.0, 6.0);
  long above_before = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const double max_force = std::pow(10.0, exponent(rng));
    const Vec3 tau = Vec3(unit(rng), unit(rng), trial % 2 ? unit(rng) : 0.0).normalized() *
                     max_force * (1.0 + std::pow(10.0, exponent(rng)));
    const double tau_norm = tau.norm();
    ASSERT_GT(tau_norm, max_force);
    above_before += ((max_force / tau_norm) * tau).norm() > max_force;
    const Vec3 applied = SaturateInput(tau, max_force, tau_norm);
    ASSERT_LE(applied.norm(), max_force) << "trial " << trial;
    ASSERT_LE(SaturateInput(tau, max_force).norm(), max_force) << "trial " << trial;
    // still the same direction, and as close to the limit as the doubles allow
    ASSERT_GT(applied.norm(), max_force * (1.0 - 1e-14)) << "trial " << trial;
    ASSERT_LT((applied.normalized() - tau.normalized()).norm(), 1e-14) << "trial " << trial;
  }
  EXPECT_GT(above_before, 0) << "the plain scaling never overshot: the test shows nothing";
}

// What Bullet received, read back from Bullet's own velocity update: with no contact, Bullet
// steps v1 = v0 + F dt / m, and F = sat(tau) - eta v0 - tau_d (the damping and the disturbance
// are explicit forces), so m (v1 - v0) / dt + eta v0 + tau_d is the actuator's force that reached
// the plant. It never exceeds the limit (within the rounding of that difference), while the
// commanded input does.
TEST(Saturation, TheForceThatReachesBulletNeverExceedsTheLimit) {
  for (const std::string mode : {"none", "freeze_adaptation"}) {
    SCOPED_TRACE(mode);
    const Scene scene = LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml",
                                      {"duration=2", "robots.max_force=" + std::to_string(kLimit),
                                       "controller.saturation=" + mode});
    Simulation sim(scene);
    double max_commanded = 0.0, max_reached = 0.0;
    long saturated_steps = 0;
    while (sim.step_index() < scene.steps()) {
      ASSERT_TRUE(sim.Step()) << sim.stop_reason().value_or("");
      ASSERT_EQ(sim.metrics().penetrating_pairs, 0);  // no contact: Bullet's step is F dt / m
      for (int i = 0; i < scene.n_robots(); ++i) {
        const RobotSpec& robot = scene.robots[static_cast<size_t>(i)];
        const Vec3 v0 = sim.velocities()[i], v1 = sim.current_velocities()[i];
        const Vec3 reached =
            robot.mass * (v1 - v0) / scene.dt + robot.damping * v0 + sim.disturbances()[i];
        max_reached = std::max(max_reached, reached.norm());
        max_commanded = std::max(max_commanded, sim.applied_input()[i].norm());
        saturated_steps += sim.saturated()[i];
      }
    }
    EXPECT_GT(max_commanded, kLimit);
    EXPECT_GT(saturated_steps, 0);
    EXPECT_LE(max_reached, kLimit + 1e-9);
    EXPECT_GT(max_reached, kLimit - 1e-6);  // the limit is reached, so the read-back is the force
  }
}

TEST(Saturation, Paper2dAppliedInputNeverExceedsTheLimit) {
  const Measured unlimited = RunPaper2d({});
  EXPECT_FALSE(unlimited.summary.actuator_limited);
  EXPECT_EQ(unlimited.summary.peak_tau_applied, unlimited.summary.peak_tau_norm);
  EXPECT_EQ(unlimited.summary.saturated_fraction, 0.0);
  EXPECT_EQ(unlimited.summary.longest_saturation_s, 0.0);
  ASSERT_GT(unlimited.summary.peak_tau_norm, kLimit);

  const std::string limit = "robots.max_force=" + std::to_string(kLimit);
  std::vector<Measured> limited;
  for (const std::string mode : {"none", "freeze_adaptation"}) {
    SCOPED_TRACE(mode);
    limited.push_back(RunPaper2d({limit, "controller.saturation=" + mode}));
    const Measured& m = limited.back();
    const RunSummary& s = m.summary;
    EXPECT_TRUE(s.actuator_limited);
    EXPECT_TRUE(s.completed) << s.failure_reason.value_or("");
    EXPECT_GT(s.peak_tau_norm, kLimit);     // commanded beyond the limit
    EXPECT_LE(s.peak_tau_applied, kLimit);  // applied never, not by an ulp
    EXPECT_LE(m.estimates.max_applied, kLimit);
    EXPECT_GT(s.saturated_fraction, 0.0);
    EXPECT_LT(s.saturated_fraction, 1.0);
    EXPECT_GT(s.longest_saturation_s, s.dt);
    EXPECT_EQ(s.peak_tau_norm, m.estimates.max_commanded);
  }
  // saturation is never silent: the verdict and summary.json report it
  const std::string verdict = Verdict(limited[0].summary, "");
  EXPECT_NE(verdict.find("actuator limit: peak applied |tau| = 20 N"), std::string::npos)
      << verdict;
  EXPECT_EQ(Verdict(unlimited.summary, "").find("actuator limit"), std::string::npos);
  const std::string json = SummaryJson(limited[0].summary);
  for (const char* key : {"\"peak_tau_applied\"", "\"saturated_fraction\"",
                          "\"longest_saturation_s\"", "\"tau_jump_steps\""})
    EXPECT_NE(json.find(key), std::string::npos) << key << "\n" << json;

  // measured (12 s, 20 N): plain clipping winds beta_hat up to about twice the unlimited run's
  // largest value (0.31 against 0.16); freezing keeps it below the unlimited run's (0.13). The
  // mass/damping error is not improved by freezing on this scene (1.29 against 1.11 unlimited,
  // 1.11 plain; it starts at 1.1): freezing only stops the integration while saturated.
  const Measured &plain = limited[0], &aware = limited[1];
  EXPECT_GT(plain.estimates.max_beta_hat, 1.5 * unlimited.estimates.max_beta_hat);
  EXPECT_LE(aware.estimates.max_beta_hat, unlimited.estimates.max_beta_hat);
  EXPECT_LT(aware.estimates.max_theta_error, 1.25 * unlimited.estimates.max_theta_error);
  // the wound-up plain law commands more than the frozen one
  EXPECT_GT(plain.summary.peak_tau_norm, aware.summary.peak_tau_norm);
}

// With a 10 N limit the plain law winds up until it diverges: theta_hat grows without bound
// (measured over the full 40 s scene: |theta_hat - theta| 3e12, commanded |tau| 1e26 N) and the
// run stops at t = 3.8 s with two robots within r in T space. freeze_adaptation completes with
// bounded estimates (docs/saturation.md, README "Actuator limits").
TEST(Saturation, Paper2dPlainClippingDivergesAtTenNewtonsFreezingDoesNot) {
  const Measured plain = RunPaper2d({"robots.max_force=10", "controller.saturation=none"});
  const Measured aware =
      RunPaper2d({"robots.max_force=10", "controller.saturation=freeze_adaptation"});
  EXPECT_FALSE(plain.summary.completed);
  ASSERT_TRUE(plain.summary.failure_reason.has_value());
  EXPECT_NE(plain.summary.failure_reason->find("within the safe distance"), std::string::npos)
      << *plain.summary.failure_reason;
  EXPECT_GT(plain.estimates.max_theta_error, 1e3);
  EXPECT_GT(plain.estimates.max_beta_hat, 10.0);
  EXPECT_TRUE(aware.summary.completed) << aware.summary.failure_reason.value_or("");
  EXPECT_LT(aware.estimates.max_theta_error, 2.5);
  EXPECT_LT(aware.estimates.max_beta_hat, 0.5);
  EXPECT_LE(aware.summary.peak_tau_applied, 10.0 * (1.0 + 1e-12));
  EXPECT_GT(aware.summary.min_sep_T, aware.summary.safe_distance_r);
  EXPECT_EQ(aware.summary.collision_steps, 0);
}

}  // namespace
}  // namespace rt
