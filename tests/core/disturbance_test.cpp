// Tests for core/disturbance: every kind stays within its bound on dense samples in 2D and 3D
// (and keeps z = 0 in 2D), is reproducible for the same seed, differs across robots and seeds
// where it is random, has the documented step/pulse timing, sinusoid formula and frequency
// band; names round-trip; ValidateDisturbance names the broken rule.
#include "core/disturbance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/random.h"

namespace rt {
namespace {

DisturbanceSpec Spec(DisturbanceKind kind, double bound) {
  DisturbanceSpec spec;
  spec.kind = kind;
  spec.bound = bound;
  spec.t_start = 1.0;
  spec.t_end = 3.0;
  spec.frequencies_hz = {0.3, 1.1, 2.0};
  spec.weights = {0.5, 0.3, 0.2};
  spec.components = 6;
  spec.frequency_min_hz = 0.2;
  spec.frequency_max_hz = 1.5;
  return spec;
}

const std::vector<DisturbanceKind> kAllKinds = {DisturbanceKind::kNone, DisturbanceKind::kConstant,
                                                DisturbanceKind::kStep, DisturbanceKind::kSinusoid,
                                                DisturbanceKind::kRandom};

TEST(Disturbance, BoundedOnDenseSamples) {
  for (const DisturbanceKind kind : kAllKinds) {
    for (const int dim : {2, 3}) {
      const DisturbanceSpec spec = Spec(kind, 2.5);
      ASSERT_NO_THROW(ValidateDisturbance(spec));
      const auto robots = MakeDisturbances(spec, 5, dim, 1234);
      ASSERT_EQ(robots.size(), 5u);
      double largest = 0.0;
      for (const RobotDisturbance& d : robots) {
        EXPECT_EQ(d.bound(), 2.5);
        for (int k = 0; k <= 40000; ++k) {
          const double t = -2.0 + 1e-3 * k;  // also before t = 0
          const Vec3 tau = d.Eval(t);
          ASSERT_TRUE(tau.allFinite());
          ASSERT_LE(tau.norm(), 2.5 * (1.0 + 1e-12))
              << DisturbanceName(kind) << " dim " << dim << " t " << t;
          if (dim == 2) {
            ASSERT_EQ(tau.z(), 0.0);
          }
          largest = std::max(largest, tau.norm());
        }
      }
      SCOPED_TRACE(DisturbanceName(kind) + " dim " + std::to_string(dim));
      if (kind == DisturbanceKind::kNone) {
        EXPECT_EQ(largest, 0.0);
      } else if (kind == DisturbanceKind::kConstant || kind == DisturbanceKind::kStep) {
        EXPECT_NEAR(largest, 2.5, 1e-12);  // the bound is reached
      } else {
        EXPECT_GT(largest, 0.3 * 2.5);  // not trivially small
      }
    }
  }
}

TEST(Disturbance, ReproducibleForTheSameSeed) {
  for (const DisturbanceKind kind : kAllKinds) {
    const DisturbanceSpec spec = Spec(kind, 1.0);
    const auto a = MakeDisturbances(spec, 4, 3, 77);
    const auto b = MakeDisturbances(spec, 4, 3, 77);
    for (int i = 0; i < 4; ++i)
      for (double t : {0.0, 0.5, 1.5, 2.7, 10.0, 123.4}) EXPECT_EQ(a[i].Eval(t), b[i].Eval(t));
    // a robot built directly from DeriveSeed(seed, i) is the same robot
    const RobotDisturbance direct(spec, 3, DeriveSeed(77, 2));
    for (double t : {0.0, 1.5, 9.0}) EXPECT_EQ(direct.Eval(t), a[2].Eval(t));
  }
}

/// Largest difference between two disturbances over a few samples inside the step's window.
double MaxDifference(const RobotDisturbance& a, const RobotDisturbance& b) {
  double worst = 0.0;
  for (double t = 1.0; t < 3.0; t += 0.05) worst = std::max(worst, (a.Eval(t) - b.Eval(t)).norm());
  return worst;
}

TEST(Disturbance, RandomKindsDifferAcrossRobotsAndSeeds) {
  for (const DisturbanceKind kind : {DisturbanceKind::kConstant, DisturbanceKind::kStep,
                                     DisturbanceKind::kSinusoid, DisturbanceKind::kRandom}) {
    for (const int dim : {2, 3}) {
      SCOPED_TRACE(DisturbanceName(kind) + " dim " + std::to_string(dim));
      const DisturbanceSpec spec = Spec(kind, 1.0);
      const auto a = MakeDisturbances(spec, 6, dim, 5);
      const auto b = MakeDisturbances(spec, 6, dim, 6);
      for (int i = 0; i < 6; ++i) {
        for (int j = i + 1; j < 6; ++j) EXPECT_GT(MaxDifference(a[i], a[j]), 1e-3) << i << " " << j;
        EXPECT_GT(MaxDifference(a[i], b[i]), 1e-3) << "robot " << i;
      }
    }
  }
}

TEST(Disturbance, DeterministicKindsAreTheSameForEveryRobot) {
  DisturbanceSpec constant = Spec(DisturbanceKind::kConstant, 2.0);
  constant.random_direction = false;
  constant.direction = Vec3(3.0, 4.0, 12.0);
  const auto c3 = MakeDisturbances(constant, 3, 3, 1);
  for (const auto& d : c3)
    EXPECT_LT((d.Eval(5.0) - 2.0 * Vec3(3.0, 4.0, 12.0) / 13.0).norm(), 1e-15);
  // 2D: the direction is projected onto the plane, then normalised
  const auto c2 = MakeDisturbances(constant, 3, 2, 1);
  for (const auto& d : c2) EXPECT_LT((d.Eval(5.0) - 2.0 * Vec3(0.6, 0.8, 0.0)).norm(), 1e-15);

  DisturbanceSpec sine = Spec(DisturbanceKind::kSinusoid, 3.0);
  sine.random_phase = false;
  const auto s = MakeDisturbances(sine, 3, 2, 9);
  for (double t : {0.1, 0.77, 2.5}) {
    // bound / sqrt(dim) per axis times sum_k w_k sin(2 pi f_k t), weights already summing to 1
    double wave = 0.0;
    for (size_t k = 0; k < 3; ++k)
      wave += sine.weights[k] * std::sin(2.0 * std::numbers::pi * sine.frequencies_hz[k] * t);
    const Vec3 expected = 3.0 / std::sqrt(2.0) * Vec3(wave, wave, 0.0);
    for (const auto& d : s) EXPECT_LT((d.Eval(t) - expected).norm(), 1e-14) << "t " << t;
  }
}

TEST(Disturbance, SinusoidWeightsAreNormalised) {
  DisturbanceSpec spec = Spec(DisturbanceKind::kSinusoid, 1.0);
  spec.random_phase = false;
  spec.frequencies_hz = {0.0, 0.25};
  spec.weights = {3.0, 1.0};  // sum 4: normalised to 0.75, 0.25
  const RobotDisturbance d(spec, 3, 0);
  // sin(0 + 0) = 0 for the zero frequency, sin(2 pi 0.25 * 1) = 1
  EXPECT_NEAR(d.Eval(1.0).x(), 0.25 / std::sqrt(3.0), 1e-15);
  // empty weights: equal
  spec.weights.clear();
  const RobotDisturbance e(spec, 3, 0);
  EXPECT_NEAR(e.Eval(1.0).x(), 0.5 / std::sqrt(3.0), 1e-15);
}

TEST(Disturbance, StepAndPulseTiming) {
  DisturbanceSpec step = Spec(DisturbanceKind::kStep, 1.5);
  step.random_direction = false;
  step.direction = Vec3::UnitY();
  step.t_end = -1.0;  // < t_start: stays on
  const RobotDisturbance s(step, 2, 0);
  EXPECT_EQ(s.Eval(0.999), Vec3::Zero());
  EXPECT_EQ(s.Eval(1.0), Vec3(0.0, 1.5, 0.0));
  EXPECT_EQ(s.Eval(1e6), Vec3(0.0, 1.5, 0.0));

  DisturbanceSpec pulse = step;
  pulse.t_end = 3.0;
  const RobotDisturbance p(pulse, 3, 0);
  EXPECT_EQ(p.Eval(-5.0), Vec3::Zero());
  EXPECT_EQ(p.Eval(0.999), Vec3::Zero());
  EXPECT_EQ(p.Eval(1.0), Vec3(0.0, 1.5, 0.0));
  EXPECT_EQ(p.Eval(2.999), Vec3(0.0, 1.5, 0.0));
  EXPECT_EQ(p.Eval(3.0), Vec3::Zero());
  EXPECT_EQ(p.Eval(50.0), Vec3::Zero());
  // a random step direction is a unit vector times the bound
  const auto random_steps = MakeDisturbances(Spec(DisturbanceKind::kStep, 1.5), 4, 3, 3);
  for (const auto& d : random_steps) {
    EXPECT_EQ(d.Eval(0.5), Vec3::Zero());
    EXPECT_NEAR(d.Eval(2.0).norm(), 1.5, 1e-14);
    EXPECT_EQ(d.Eval(3.5), Vec3::Zero());
  }
  // constant ignores the timing
  const auto constants = MakeDisturbances(Spec(DisturbanceKind::kConstant, 1.5), 2, 2, 3);
  EXPECT_NEAR(constants[0].Eval(-10.0).norm(), 1.5, 1e-14);
}

TEST(Disturbance, RandomIsBandLimited) {
  // every component has frequency <= f_max, so |d tau/dt| <= 2 pi f_max bound
  const DisturbanceSpec spec = Spec(DisturbanceKind::kRandom, 2.0);
  const double rate_bound = 2.0 * std::numbers::pi * spec.frequency_max_hz * spec.bound;
  const double rate_floor = 2.0 * std::numbers::pi * spec.frequency_min_hz;  // per unit of size
  for (const auto& d : MakeDisturbances(spec, 5, 3, 21)) {
    double fastest = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const double t = 1e-3 * k, h = 1e-6;
      const double rate = ((d.Eval(t + h) - d.Eval(t - h)) / (2.0 * h)).norm();
      EXPECT_LE(rate, rate_bound * (1.0 + 1e-6)) << "t " << t;
      fastest = std::max(fastest, rate);
    }
    EXPECT_GT(fastest, 0.1 * rate_floor);
  }
  // with a single frequency the band collapses: a sinusoid of exactly that frequency
  DisturbanceSpec narrow = spec;
  narrow.frequency_min_hz = narrow.frequency_max_hz = 0.5;
  const RobotDisturbance d(narrow, 2, 4);
  for (double t : {0.3, 1.1, 4.2}) EXPECT_LT((d.Eval(t + 2.0) - d.Eval(t)).norm(), 1e-12);
}

TEST(Disturbance, NamesRoundTrip) {
  for (const DisturbanceKind kind : kAllKinds)
    EXPECT_EQ(ParseDisturbanceKind(DisturbanceName(kind)), kind);
  EXPECT_EQ(DisturbanceName(DisturbanceKind::kRandom), "random");
  try {
    ParseDisturbanceKind("gaussian");
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gaussian"), std::string::npos) << e.what();
  }
}

void ExpectInvalid(const DisturbanceSpec& spec, const std::string& needle) {
  try {
    ValidateDisturbance(spec);
    FAIL() << "expected invalid_argument containing '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Disturbance, ValidateDisturbance) {
  for (const DisturbanceKind kind : kAllKinds)
    EXPECT_NO_THROW(ValidateDisturbance(Spec(kind, 1.0)));
  DisturbanceSpec s = Spec(DisturbanceKind::kConstant, -1.0);
  ExpectInvalid(s, "bound");
  s.bound = std::numeric_limits<double>::infinity();
  ExpectInvalid(s, "bound");
  s.bound = std::nan("");
  ExpectInvalid(s, "bound");
  s = Spec(DisturbanceKind::kStep, 1.0);
  s.random_direction = false;
  s.direction = Vec3::Zero();
  ExpectInvalid(s, "direction");
  s.random_direction = true;  // the direction is unused then
  EXPECT_NO_THROW(ValidateDisturbance(s));

  s = Spec(DisturbanceKind::kSinusoid, 1.0);
  s.frequencies_hz.clear();
  s.weights.clear();
  ExpectInvalid(s, "frequencies");
  s.frequencies_hz = {0.5, -0.1};
  ExpectInvalid(s, "frequencies");
  s.frequencies_hz = {0.5, std::numeric_limits<double>::infinity()};
  ExpectInvalid(s, "frequencies");
  s.frequencies_hz = {0.5, 1.0};
  s.weights = {1.0};
  ExpectInvalid(s, "weights");
  s.weights = {1.0, -1.0};
  ExpectInvalid(s, "weights");
  s.weights = {0.0, 0.0};
  ExpectInvalid(s, "weights");
  s.weights = {0.0, 2.0};
  EXPECT_NO_THROW(ValidateDisturbance(s));

  s = Spec(DisturbanceKind::kRandom, 1.0);
  s.components = 0;
  ExpectInvalid(s, "components");
  s.components = 3;
  s.frequency_min_hz = 2.0;
  s.frequency_max_hz = 1.0;
  ExpectInvalid(s, "frequency");
  s.frequency_min_hz = -0.5;
  ExpectInvalid(s, "frequency");
  s.frequency_min_hz = 0.5;
  s.frequency_max_hz = std::numeric_limits<double>::infinity();
  ExpectInvalid(s, "frequency");
  s.frequency_max_hz = std::nan("");
  ExpectInvalid(s, "frequency");
}

}  // namespace
}  // namespace rt
