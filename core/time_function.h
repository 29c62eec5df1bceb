#pragma once
/// Scalar functions of time with exact first and second derivatives.
///
/// Every scalar parameter of the region motion (origin components, rotation angle, scale,
/// shear) is a TimeFunction: a sum of terms, each a constant, a linear ramp, a sinusoid, a C2
/// smooth step, or a C2 natural cubic spline through waypoints.
#include <string>
#include <vector>

namespace rt {

/// Value f(t), rate f'(t) and acceleration f''(t) of a time function.
struct TimeSample {
  double value = 0.0;
  double rate = 0.0;
  double accel = 0.0;
};

class TimeFunction {
 public:
  /// f(t) = 0.
  TimeFunction() = default;

  /// f(t) = value.
  static TimeFunction Constant(double value);
  /// f(t) = initial + rate * t.
  static TimeFunction Ramp(double initial, double rate);
  /// f(t) = offset + amplitude * sin(2 pi frequency_hz t + phase_rad).
  static TimeFunction Sinusoid(double offset, double amplitude, double frequency_hz,
                               double phase_rad);
  /// C2 quintic step from `from` (t <= t0) to `to` (t >= t1); throws unless t1 > t0.
  static TimeFunction SmoothStep(double from, double to, double t0, double t1);
  /// Natural cubic spline through (times[k], values[k]); linear beyond the ends (still C2,
  /// since a natural spline has zero curvature there). Throws unless times are strictly
  /// increasing and there are at least two waypoints.
  static TimeFunction Spline(const std::vector<double>& times, const std::vector<double>& values);

  /// Sum of two functions (terms are concatenated).
  TimeFunction operator+(const TimeFunction& other) const;

  /// f, f', f'' at t (s). No allocation.
  TimeSample Eval(double t) const;

  /// True when f is identically a constant (no time dependence).
  bool IsConstant() const;

  /// A short human description, e.g. "1 + 0.5 sin(2 pi 0.1 t)".
  std::string Describe() const;

 private:
  enum class Kind { kConstant, kRamp, kSinusoid, kSmoothStep, kSpline };
  struct Term {
    Kind kind = Kind::kConstant;
    double a = 0.0, b = 0.0, c = 0.0, d = 0.0;  // meaning depends on kind
    std::vector<double> times, values, second;  // spline knots and second derivatives
  };
  static Term MakeTerm(Kind kind, double a = 0.0, double b = 0.0, double c = 0.0, double d = 0.0);
  static TimeSample EvalTerm(const Term& term, double t);
  std::vector<Term> terms_;
};

}  // namespace rt
