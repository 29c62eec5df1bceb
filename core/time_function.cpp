#include "core/time_function.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "core/validation_error.h"

namespace rt {

TimeFunction::Term TimeFunction::MakeTerm(Kind kind, double a, double b, double c, double d) {
  Term term;
  term.kind = kind;
  term.a = a;
  term.b = b;
  term.c = c;
  term.d = d;
  return term;
}

TimeFunction TimeFunction::Constant(double value) {
  TimeFunction f;
  f.terms_.push_back(MakeTerm(Kind::kConstant, value));
  return f;
}

TimeFunction TimeFunction::Ramp(double initial, double rate) {
  TimeFunction f;
  f.terms_.push_back(MakeTerm(Kind::kRamp, initial, rate));
  return f;
}

TimeFunction TimeFunction::Sinusoid(double offset, double amplitude, double frequency_hz,
                                    double phase_rad) {
  TimeFunction f;
  f.terms_.push_back(MakeTerm(Kind::kSinusoid, offset, amplitude, frequency_hz, phase_rad));
  return f;
}

TimeFunction TimeFunction::SmoothStep(double from, double to, double t0, double t1) {
  if (!(t1 > t0))
    throw ValidationError(ValidationSubject::kTimeFunction, "t1",
                          "smooth_step: t1 must be greater than t0");
  TimeFunction f;
  f.terms_.push_back(MakeTerm(Kind::kSmoothStep, from, to, t0, t1));
  return f;
}

TimeFunction TimeFunction::Spline(const std::vector<double>& times,
                                  const std::vector<double>& values) {
  if (times.size() != values.size())
    throw ValidationError(ValidationSubject::kTimeFunction, "values",
                          "spline: times and values must have the same length");
  if (times.size() < 2)
    throw ValidationError(ValidationSubject::kTimeFunction, "times",
                          "spline: needs at least two waypoints");
  for (size_t k = 1; k < times.size(); ++k)
    if (!(times[k] > times[k - 1]))
      throw ValidationError(ValidationSubject::kTimeFunction, "times",
                            "spline: times must be strictly increasing");
  // natural cubic spline: solve the tridiagonal system for the knot second derivatives
  const size_t m = times.size();
  std::vector<double> second(m, 0.0);
  if (m > 2) {
    std::vector<double> diag(m, 0.0), rhs(m, 0.0), upper(m, 0.0);
    for (size_t k = 1; k + 1 < m; ++k) {
      const double h0 = times[k] - times[k - 1];
      const double h1 = times[k + 1] - times[k];
      diag[k] = 2.0 * (h0 + h1);
      upper[k] = h1;
      rhs[k] = 6.0 * ((values[k + 1] - values[k]) / h1 - (values[k] - values[k - 1]) / h0);
    }
    // forward elimination (Thomas algorithm) on rows 1..m-2; lower coefficient of row k is h0
    for (size_t k = 2; k + 1 < m; ++k) {
      const double lower = times[k] - times[k - 1];
      const double w = lower / diag[k - 1];
      diag[k] -= w * upper[k - 1];
      rhs[k] -= w * rhs[k - 1];
    }
    for (size_t k = m - 2; k >= 1; --k) {
      second[k] = (rhs[k] - upper[k] * second[k + 1]) / diag[k];
      if (k == 1) break;
    }
  }
  TimeFunction f;
  Term term = MakeTerm(Kind::kSpline);
  term.times = times;
  term.values = values;
  term.second = std::move(second);
  f.terms_.push_back(std::move(term));
  return f;
}

TimeFunction TimeFunction::operator+(const TimeFunction& other) const {
  TimeFunction sum = *this;
  sum.terms_.insert(sum.terms_.end(), other.terms_.begin(), other.terms_.end());
  return sum;
}

TimeSample TimeFunction::Eval(double t) const {
  TimeSample out;
  for (const Term& term : terms_) {
    const TimeSample s = EvalTerm(term, t);
    out.value += s.value;
    out.rate += s.rate;
    out.accel += s.accel;
  }
  return out;
}

bool TimeFunction::IsConstant() const {
  for (const Term& term : terms_) {
    if (term.kind == Kind::kConstant) continue;
    if (term.kind == Kind::kRamp && term.b == 0.0) continue;
    if (term.kind == Kind::kSinusoid && (term.b == 0.0 || term.c == 0.0)) continue;
    return false;
  }
  return true;
}

TimeSample TimeFunction::EvalTerm(const Term& term, double t) {
  switch (term.kind) {
    case Kind::kConstant:
      return {term.a, 0.0, 0.0};
    case Kind::kRamp:
      return {term.a + term.b * t, term.b, 0.0};
    case Kind::kSinusoid: {
      const double omega = 2.0 * std::numbers::pi * term.c;
      const double angle = omega * t + term.d;
      const double sn = std::sin(angle), cs = std::cos(angle);
      return {term.a + term.b * sn, term.b * omega * cs, -term.b * omega * omega * sn};
    }
    case Kind::kSmoothStep: {
      const double span = term.d - term.c;
      const double s = std::clamp((t - term.c) / span, 0.0, 1.0);
      const double jump = term.b - term.a;
      const double shape = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
      const double shape1 = 30.0 * s * s * (1.0 - s) * (1.0 - s);
      const double shape2 = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s);
      return {term.a + jump * shape, jump * shape1 / span, jump * shape2 / (span * span)};
    }
    case Kind::kSpline: {
      const auto& ts = term.times;
      const auto& vs = term.values;
      const auto& ms = term.second;
      const size_t m = ts.size();
      // linear extrapolation beyond the ends with the end slope
      auto slope_at = [&](size_t k0) {  // derivative at the left (k0) or right end of [k0, k0+1]
        const double h = ts[k0 + 1] - ts[k0];
        return std::pair{(vs[k0 + 1] - vs[k0]) / h - h * (2.0 * ms[k0] + ms[k0 + 1]) / 6.0,
                         (vs[k0 + 1] - vs[k0]) / h + h * (ms[k0] + 2.0 * ms[k0 + 1]) / 6.0};
      };
      if (t <= ts.front()) {
        const double slope = slope_at(0).first;
        return {vs.front() + slope * (t - ts.front()), slope, 0.0};
      }
      if (t >= ts.back()) {
        const double slope = slope_at(m - 2).second;
        return {vs.back() + slope * (t - ts.back()), slope, 0.0};
      }
      const size_t k =
          static_cast<size_t>(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin()) - 1;
      const double h = ts[k + 1] - ts[k];
      const double a = (ts[k + 1] - t) / h;
      const double b = (t - ts[k]) / h;
      const double value = a * vs[k] + b * vs[k + 1] +
                           ((a * a * a - a) * ms[k] + (b * b * b - b) * ms[k + 1]) * h * h / 6.0;
      const double rate = (vs[k + 1] - vs[k]) / h - (3.0 * a * a - 1.0) * h * ms[k] / 6.0 +
                          (3.0 * b * b - 1.0) * h * ms[k + 1] / 6.0;
      const double accel = a * ms[k] + b * ms[k + 1];
      return {value, rate, accel};
    }
  }
  return {};
}

std::string TimeFunction::Describe() const {
  if (terms_.empty()) return "0";
  std::ostringstream out;
  for (size_t i = 0; i < terms_.size(); ++i) {
    const Term& term = terms_[i];
    if (i > 0) out << " + ";
    switch (term.kind) {
      case Kind::kConstant:
        out << term.a;
        break;
      case Kind::kRamp:
        out << term.a << " + " << term.b << " t";
        break;
      case Kind::kSinusoid:
        out << term.a << " + " << term.b << " sin(2 pi " << term.c << " t + " << term.d << ")";
        break;
      case Kind::kSmoothStep:
        out << "smooth_step(" << term.a << " -> " << term.b << ", " << term.c << ".." << term.d
            << ")";
        break;
      case Kind::kSpline:
        out << "spline(" << term.times.size() << " waypoints)";
        break;
    }
  }
  return out.str();
}

}  // namespace rt
