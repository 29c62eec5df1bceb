#include "app/study/statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace rt {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Continued fraction of the regularised incomplete beta function (modified Lentz).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1.0e-300;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 500; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < 1.0e-15) break;
  }
  return h;
}

/// Regularised incomplete beta function I_x(a, b).
double IncompleteBeta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                                a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * BetaContinuedFraction(a, b, x) / a;
  return 1.0 - front * BetaContinuedFraction(b, a, 1.0 - x) / b;
}

/// P(T <= t) for Student's t with `dof` degrees of freedom.
double StudentTCdf(double t, double dof) {
  const double tail = 0.5 * IncompleteBeta(0.5 * dof, 0.5, dof / (dof + t * t));
  return t >= 0.0 ? 1.0 - tail : tail;
}

}  // namespace

double Percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  const double h = p * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
}

SampleStats Summarize(const std::vector<double>& values) {
  SampleStats s;
  s.n = values.size();
  if (values.empty()) {
    s.mean = s.std = s.min = s.p5 = s.p50 = s.p95 = s.max = kNaN;
    return s;
  }
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(s.n);
  double squares = 0.0;
  for (double v : values) squares += (v - s.mean) * (v - s.mean);
  s.std = s.n > 1 ? std::sqrt(squares / static_cast<double>(s.n - 1)) : kNaN;
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  s.p5 = Percentile(sorted, 0.05);
  s.p50 = Percentile(sorted, 0.50);
  s.p95 = Percentile(sorted, 0.95);
  return s;
}

double StudentTQuantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0 && dof > 0.0)) return kNaN;
  if (p < 0.5) return -StudentTQuantile(1.0 - p, dof);
  // bisection on the monotone CDF: t(0.9995, 1) is about 637, so [0, 1e7] brackets any use
  double lo = 0.0, hi = 1.0e7;
  for (int i = 0; i < 200 && hi - lo > 1.0e-13 * (1.0 + lo); ++i) {
    const double mid = 0.5 * (lo + hi);
    (StudentTCdf(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

PairedDifference PairedT(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) std::abort();  // pairs by construction
  PairedDifference r;
  r.n = a.size();
  std::vector<double> d(a.size());
  size_t lower = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    d[k] = a[k] - b[k];
    lower += a[k] < b[k];
  }
  const SampleStats s = Summarize(d);
  r.mean = s.mean;
  r.std = s.std;
  r.mean_a = Summarize(a).mean;
  r.mean_b = Summarize(b).mean;
  r.fraction_a_lower = r.n ? static_cast<double>(lower) / static_cast<double>(r.n) : kNaN;
  if (r.n < 2) {
    r.t_critical = r.ci_low = r.ci_high = kNaN;
    return r;
  }
  r.t_critical = StudentTQuantile(0.975, static_cast<double>(r.n - 1));
  const double half = r.t_critical * r.std / std::sqrt(static_cast<double>(r.n));
  r.ci_low = r.mean - half;
  r.ci_high = r.mean + half;
  return r;
}

}  // namespace rt
