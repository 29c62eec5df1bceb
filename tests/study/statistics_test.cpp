// Tests for app/study/statistics: percentiles as numpy's default, Student t quantiles against
// tabulated values, and the paired t confidence interval.
#include "app/study/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rt {
namespace {

TEST(BatchStats, SummarizeMatchesNumpy) {
  const SampleStats s = Summarize({10, 1, 9, 2, 8, 3, 7, 4, 6, 5});
  EXPECT_EQ(s.n, 10u);
  EXPECT_DOUBLE_EQ(s.mean, 5.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(82.5 / 9.0));
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 10.0);
  // numpy.percentile([1..10], [5, 50, 95]) = [1.45, 5.5, 9.55]
  EXPECT_DOUBLE_EQ(s.p5, 1.45);
  EXPECT_DOUBLE_EQ(s.p50, 5.5);
  EXPECT_DOUBLE_EQ(s.p95, 9.55);
}

TEST(BatchStats, SmallSamples) {
  const SampleStats empty = Summarize({});
  EXPECT_EQ(empty.n, 0u);
  EXPECT_TRUE(std::isnan(empty.mean));
  const SampleStats one = Summarize({3.0});
  EXPECT_EQ(one.mean, 3.0);
  EXPECT_EQ(one.p5, 3.0);
  EXPECT_EQ(one.p95, 3.0);
  EXPECT_TRUE(std::isnan(one.std));
}

TEST(BatchStats, StudentTQuantiles) {
  EXPECT_NEAR(StudentTQuantile(0.975, 1), 12.706204736, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 9), 2.262157163, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 30), 2.042272456, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 1000), 1.962339081, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.025, 9), -2.262157163, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.5, 4), 0.0, 1e-12);
}

TEST(BatchStats, PairedTInterval) {
  const std::vector<double> a = {1.0, 2.0, 3.0, 4.0};
  const std::vector<double> b = {1.5, 2.2, 3.9, 4.4};
  const PairedDifference d = PairedT(a, b);
  // d = [-0.5, -0.2, -0.9, -0.4]: mean -0.5, std 0.29439, t(0.975, 3) = 3.182446
  EXPECT_EQ(d.n, 4u);
  EXPECT_NEAR(d.mean, -0.5, 1e-12);
  EXPECT_NEAR(d.std, 0.294392028877595, 1e-12);
  EXPECT_NEAR(d.t_critical, 3.182446305, 1e-8);
  EXPECT_NEAR(d.ci_low, -0.5 - 3.182446305 * 0.294392028877595 / 2.0, 1e-8);
  EXPECT_NEAR(d.ci_high, -0.5 + 3.182446305 * 0.294392028877595 / 2.0, 1e-8);
  EXPECT_EQ(d.fraction_a_lower, 1.0);
  EXPECT_DOUBLE_EQ(d.mean_a, 2.5);
  EXPECT_TRUE(std::isnan(PairedT({1.0}, {2.0}).ci_low));
}

}  // namespace
}  // namespace rt
