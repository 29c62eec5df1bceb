#pragma once
/// Statistics of a study's runs: per-metric summaries and paired differences between
/// controllers (summary.json). Plain functions of vectors; deterministic for a given order.
#include <cstddef>
#include <vector>

namespace rt {

/// Summary of a sample. With n = 0 every number is NaN; std is NaN for n < 2.
struct SampleStats {
  size_t n = 0;
  double mean = 0.0;
  double std = 0.0;  ///< sample standard deviation (n - 1)
  double min = 0.0, p5 = 0.0, p50 = 0.0, p95 = 0.0, max = 0.0;
};

/// Mean, sample std, min, percentiles (linear interpolation between order statistics, as
/// numpy's default) and max. Sums in the order given.
SampleStats Summarize(const std::vector<double>& values);

/// The p-quantile (0 <= p <= 1) of sorted values, linear interpolation; NaN when empty.
double Percentile(const std::vector<double>& sorted, double p);

/// Quantile of Student's t distribution with `dof` > 0 degrees of freedom, 0 < p < 1.
double StudentTQuantile(double p, double dof);

/// Paired difference d_k = a_k - b_k with a t-based 95% confidence interval of its mean.
struct PairedDifference {
  size_t n = 0;
  double mean = 0.0, std = 0.0;
  double ci_low = 0.0, ci_high = 0.0;  ///< mean -+ t(0.975, n - 1) std / sqrt(n); NaN if n < 2
  double t_critical = 0.0;
  double fraction_a_lower = 0.0;  ///< share of pairs with a_k < b_k
  double mean_a = 0.0, mean_b = 0.0;
};

/// a and b have the same length (pairs).
PairedDifference PairedT(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace rt
