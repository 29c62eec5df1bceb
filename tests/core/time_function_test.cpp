// Tests for core/time_function: every kind's rate and acceleration against central finite
// differences, the C2 joins of the smooth step and the spline, the spline's knot values and
// curvatures against an independent dense solve, sums, and the constructors' errors.
#include "core/time_function.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "tests/core/test_util.h"

namespace rt {
namespace {

using testing::CentralDiff;

constexpr double kH = 1e-5;
constexpr double kTol = 1e-7;

/// Checks f' and f'' of `f` at t against central differences of f and f'.
void ExpectDerivativesMatch(const TimeFunction& f, double t, double tol = kTol) {
  const TimeSample s = f.Eval(t);
  const double rate_fd = CentralDiff([&](double u) { return f.Eval(u).value; }, t, kH);
  const double accel_fd = CentralDiff([&](double u) { return f.Eval(u).rate; }, t, kH);
  EXPECT_NEAR(s.rate, rate_fd, tol * std::max(1.0, std::abs(rate_fd))) << "t = " << t;
  EXPECT_NEAR(s.accel, accel_fd, tol * std::max(1.0, std::abs(accel_fd))) << "t = " << t;
}

TEST(TimeFunction, DefaultIsZero) {
  const TimeFunction f;
  const TimeSample s = f.Eval(3.0);
  EXPECT_EQ(s.value, 0.0);
  EXPECT_EQ(s.rate, 0.0);
  EXPECT_EQ(s.accel, 0.0);
  EXPECT_TRUE(f.IsConstant());
  EXPECT_EQ(f.Describe(), "0");
}

TEST(TimeFunction, Constant) {
  const TimeFunction f = TimeFunction::Constant(2.5);
  for (double t : {-3.0, 0.0, 7.25}) {
    const TimeSample s = f.Eval(t);
    EXPECT_EQ(s.value, 2.5);
    EXPECT_EQ(s.rate, 0.0);
    EXPECT_EQ(s.accel, 0.0);
  }
  EXPECT_TRUE(f.IsConstant());
}

TEST(TimeFunction, Ramp) {
  const TimeFunction f = TimeFunction::Ramp(1.5, -0.75);
  EXPECT_DOUBLE_EQ(f.Eval(2.0).value, 1.5 - 1.5);
  EXPECT_DOUBLE_EQ(f.Eval(2.0).rate, -0.75);
  EXPECT_EQ(f.Eval(2.0).accel, 0.0);
  for (double t : {-2.0, 0.0, 0.3, 4.0}) ExpectDerivativesMatch(f, t);
  EXPECT_FALSE(f.IsConstant());
  EXPECT_TRUE(TimeFunction::Ramp(3.0, 0.0).IsConstant());
}

TEST(TimeFunction, Sinusoid) {
  const TimeFunction f = TimeFunction::Sinusoid(0.5, 2.0, 0.3, 0.7);
  // value against the formula
  const double t = 1.3;
  EXPECT_NEAR(f.Eval(t).value, 0.5 + 2.0 * std::sin(2.0 * std::numbers::pi * 0.3 * t + 0.7), 1e-14);
  for (double u : {-1.0, 0.0, 0.4, 1.3, 2.9, 10.0}) ExpectDerivativesMatch(f, u);
  EXPECT_FALSE(f.IsConstant());
  EXPECT_TRUE(TimeFunction::Sinusoid(1.0, 0.0, 0.3, 0.0).IsConstant());
  EXPECT_TRUE(TimeFunction::Sinusoid(1.0, 2.0, 0.0, 0.0).IsConstant());
}

TEST(TimeFunction, SmoothStepInsideAndOutside) {
  const TimeFunction f = TimeFunction::SmoothStep(-1.0, 3.0, 2.0, 5.0);
  // outside [t0, t1]: the end values with zero rate and acceleration
  for (double t : {-10.0, 0.0, 1.9}) {
    const TimeSample s = f.Eval(t);
    EXPECT_EQ(s.value, -1.0);
    EXPECT_EQ(s.rate, 0.0);
    EXPECT_EQ(s.accel, 0.0);
  }
  for (double t : {5.1, 8.0, 100.0}) {
    const TimeSample s = f.Eval(t);
    EXPECT_EQ(s.value, 3.0);
    EXPECT_EQ(s.rate, 0.0);
    EXPECT_EQ(s.accel, 0.0);
  }
  // midpoint: half way, peak rate 30/16 * jump / span, zero acceleration (inflection)
  const TimeSample mid = f.Eval(3.5);
  EXPECT_NEAR(mid.value, 1.0, 1e-14);
  EXPECT_NEAR(mid.rate, 4.0 * 30.0 / 16.0 / 3.0, 1e-12);
  EXPECT_NEAR(mid.accel, 0.0, 1e-12);
  // monotone between the ends
  double previous = -1.0;
  for (double t = 2.0; t <= 5.0; t += 0.01) {
    const double v = f.Eval(t).value;
    EXPECT_GE(v, previous - 1e-15);
    previous = v;
  }
  // derivatives inside and outside
  for (double t : {0.0, 1.99, 2.01, 2.7, 3.5, 4.4, 4.99, 5.01, 7.0}) ExpectDerivativesMatch(f, t);
  // at the joins f is C2 but f''' jumps: the FD of f' has an O(h) error there
  for (double t : {2.0, 5.0}) ExpectDerivativesMatch(f, t, 1e-4);
  EXPECT_FALSE(f.IsConstant());
}

TEST(TimeFunction, SmoothStepJoinsAreC2) {
  const TimeFunction f = TimeFunction::SmoothStep(0.0, 1.0, 0.0, 1.0);
  for (double eps : {1e-3, 1e-4}) {
    // value, rate and acceleration tend to the outside values at both ends
    EXPECT_NEAR(f.Eval(eps).value, 0.0, 20.0 * eps * eps * eps);
    EXPECT_NEAR(f.Eval(eps).rate, 0.0, 40.0 * eps * eps);
    EXPECT_NEAR(f.Eval(eps).accel, 0.0, 70.0 * eps);
    EXPECT_NEAR(f.Eval(1.0 - eps).value, 1.0, 20.0 * eps * eps * eps);
    EXPECT_NEAR(f.Eval(1.0 - eps).rate, 0.0, 40.0 * eps * eps);
    EXPECT_NEAR(f.Eval(1.0 - eps).accel, 0.0, 70.0 * eps);
  }
}

TEST(TimeFunction, SmoothStepRejectsEmptyInterval) {
  EXPECT_THROW(TimeFunction::SmoothStep(0.0, 1.0, 2.0, 2.0), std::invalid_argument);
  EXPECT_THROW(TimeFunction::SmoothStep(0.0, 1.0, 3.0, 2.0), std::invalid_argument);
}

/// Knot curvatures of a natural cubic spline from a dense linear solve (independent of the
/// library's tridiagonal elimination).
std::vector<double> DenseNaturalSplineCurvatures(const std::vector<double>& t,
                                                 const std::vector<double>& y) {
  const int m = static_cast<int>(t.size());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(m);
  K(0, 0) = 1.0;
  K(m - 1, m - 1) = 1.0;
  for (int k = 1; k + 1 < m; ++k) {
    const double h0 = t[k] - t[k - 1], h1 = t[k + 1] - t[k];
    K(k, k - 1) = h0 / 6.0;
    K(k, k) = (h0 + h1) / 3.0;
    K(k, k + 1) = h1 / 6.0;
    b[k] = (y[k + 1] - y[k]) / h1 - (y[k] - y[k - 1]) / h0;
  }
  const Eigen::VectorXd M = K.fullPivLu().solve(b);
  return {M.data(), M.data() + m};
}

TEST(TimeFunction, SplineKnotsAndCurvatures) {
  const std::vector<double> times = {-1.0, 0.0, 0.5, 2.0, 2.2, 4.0};
  const std::vector<double> values = {0.3, -1.0, 2.0, 0.5, 0.9, -0.4};
  const TimeFunction f = TimeFunction::Spline(times, values);
  const std::vector<double> curvature = DenseNaturalSplineCurvatures(times, values);
  for (size_t k = 0; k < times.size(); ++k) {
    const TimeSample s = f.Eval(times[k]);
    EXPECT_NEAR(s.value, values[k], 1e-12) << "knot " << k;
    EXPECT_NEAR(s.accel, curvature[k], 1e-10) << "knot " << k;
  }
  // natural ends
  EXPECT_NEAR(f.Eval(times.front()).accel, 0.0, 1e-12);
  EXPECT_NEAR(f.Eval(times.back()).accel, 0.0, 1e-12);
  EXPECT_FALSE(f.IsConstant());
}

TEST(TimeFunction, SplineThreePointsClosedForm) {
  // through (0,0), (1,1), (2,0): M_1 = -3, so f(0.5) = 0.5 + (0.125 - 0.5)(-3)/6 = 0.6875
  const TimeFunction f = TimeFunction::Spline({0.0, 1.0, 2.0}, {0.0, 1.0, 0.0});
  EXPECT_NEAR(f.Eval(1.0).accel, -3.0, 1e-12);
  EXPECT_NEAR(f.Eval(0.5).value, 0.6875, 1e-12);
  EXPECT_NEAR(f.Eval(0.0).rate, 1.5, 1e-12);
  EXPECT_NEAR(f.Eval(2.0).rate, -1.5, 1e-12);
}

TEST(TimeFunction, SplineReproducesALine) {
  const TimeFunction f = TimeFunction::Spline({0.0, 0.3, 1.0, 1.1, 3.0}, {1.0, 1.6, 3.0, 3.2, 7.0});
  for (double t = -2.0; t <= 5.0; t += 0.173) {
    const TimeSample s = f.Eval(t);
    EXPECT_NEAR(s.value, 1.0 + 2.0 * t, 1e-12);
    EXPECT_NEAR(s.rate, 2.0, 1e-12);
    EXPECT_NEAR(s.accel, 0.0, 1e-12);
  }
}

TEST(TimeFunction, SplineDerivativesInsideAtKnotsAndBeyondEnds) {
  const std::vector<double> times = {0.0, 1.0, 1.5, 3.0, 4.0};
  const std::vector<double> values = {0.0, 2.0, -1.0, 1.0, 0.5};
  const TimeFunction f = TimeFunction::Spline(times, values);
  // inside the pieces
  for (double t : {0.2, 0.77, 1.2, 2.3, 3.6}) ExpectDerivativesMatch(f, t);
  // at interior knots f is C2 but f''' jumps: the FD of f' has an O(h) error, h = 1e-5
  for (double t : {1.0, 1.5, 3.0}) ExpectDerivativesMatch(f, t, 1e-4);
  // beyond the ends: linear (zero acceleration) with the end slope
  for (double t : {-3.0, -0.5, 4.5, 10.0}) {
    ExpectDerivativesMatch(f, t);
    EXPECT_EQ(f.Eval(t).accel, 0.0);
  }
  EXPECT_NEAR(f.Eval(-2.0).value, values.front() + f.Eval(0.0).rate * -2.0, 1e-12);
  EXPECT_NEAR(f.Eval(6.0).value, values.back() + f.Eval(4.0).rate * 2.0, 1e-12);
  // the joins to the linear extension are C1 (and C2: the natural end curvature is 0)
  for (double t : {0.0, 4.0}) ExpectDerivativesMatch(f, t, 1e-4);
  for (double t : {0.0, 4.0}) {
    EXPECT_NEAR(f.Eval(t - 1e-7).rate, f.Eval(t + 1e-7).rate, 1e-6);
    EXPECT_NEAR(f.Eval(t - 1e-7).accel, f.Eval(t + 1e-7).accel, 1e-5);
  }
}

TEST(TimeFunction, SplineTwoPointsIsLinear) {
  const TimeFunction f = TimeFunction::Spline({1.0, 3.0}, {2.0, -2.0});
  for (double t : {-1.0, 1.0, 2.0, 3.0, 5.0}) {
    EXPECT_NEAR(f.Eval(t).value, 2.0 - 2.0 * (t - 1.0), 1e-12);
    EXPECT_NEAR(f.Eval(t).rate, -2.0, 1e-12);
  }
}

TEST(TimeFunction, SplineRejectsBadWaypoints) {
  EXPECT_THROW(TimeFunction::Spline({0.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(TimeFunction::Spline({}, {}), std::invalid_argument);
  EXPECT_THROW(TimeFunction::Spline({0.0, 1.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(TimeFunction::Spline({0.0, 1.0, 1.0}, {1.0, 2.0, 3.0}), std::invalid_argument);
  EXPECT_THROW(TimeFunction::Spline({0.0, 2.0, 1.0}, {1.0, 2.0, 3.0}), std::invalid_argument);
}

TEST(TimeFunction, SumAddsTermsAndDerivatives) {
  const TimeFunction a = TimeFunction::Ramp(1.0, 0.5);
  const TimeFunction b = TimeFunction::Sinusoid(0.0, 0.4, 0.7, 0.2);
  const TimeFunction c = TimeFunction::SmoothStep(0.0, 2.0, 1.0, 3.0);
  const TimeFunction d = TimeFunction::Spline({0.0, 1.0, 2.0, 4.0}, {0.0, 1.0, -1.0, 0.0});
  const TimeFunction sum = a + b + c + d + TimeFunction::Constant(-0.25);
  for (double t : {-0.5, 0.0, 0.6, 1.7, 2.5, 3.3, 5.0}) {
    const TimeSample s = sum.Eval(t);
    const TimeSample sa = a.Eval(t), sb = b.Eval(t), sc = c.Eval(t), sd = d.Eval(t);
    EXPECT_NEAR(s.value, sa.value + sb.value + sc.value + sd.value - 0.25, 1e-12);
    EXPECT_NEAR(s.rate, sa.rate + sb.rate + sc.rate + sd.rate, 1e-12);
    EXPECT_NEAR(s.accel, sa.accel + sb.accel + sc.accel + sd.accel, 1e-12);
  }
  for (double t : {-0.5, 0.6, 1.7, 2.5, 3.3, 5.0}) ExpectDerivativesMatch(sum, t);
  EXPECT_FALSE(sum.IsConstant());
  EXPECT_TRUE((TimeFunction::Constant(1.0) + TimeFunction::Ramp(2.0, 0.0)).IsConstant());
  // the operands are unchanged
  EXPECT_DOUBLE_EQ(a.Eval(2.0).value, 2.0);
}

TEST(TimeFunction, DescribeNamesTheTerms) {
  const TimeFunction f = TimeFunction::Constant(1.0) + TimeFunction::Sinusoid(0.0, 0.5, 0.1, 0.0);
  const std::string text = f.Describe();
  EXPECT_NE(text.find("sin"), std::string::npos) << text;
  EXPECT_NE(text.find(" + "), std::string::npos) << text;
  EXPECT_NE(TimeFunction::Spline({0.0, 1.0, 2.0}, {0.0, 1.0, 0.0}).Describe().find("3 waypoints"),
            std::string::npos);
}

}  // namespace
}  // namespace rt
