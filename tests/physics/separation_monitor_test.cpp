#include "physics/separation_monitor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

namespace rt {
namespace {

// The reference: every pair, O(N^2) (allowed in the test only), same closed form and same
// tie-break as the monitor, so results must agree exactly.
SeparationReport BruteForce(const std::vector<double>& radii, const std::vector<Vec3>& centres,
                            double margin) {
  SeparationReport r;
  r.min_clearance = margin;
  const int n = static_cast<int>(radii.size());
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double c = (centres[i] - centres[j]).norm() - radii[i] - radii[j];
      if (c < 0.0) ++r.penetrating_pairs;
      if (c < margin && (!r.exact || c < r.min_clearance)) {  // first (i, j) wins ties
        r.exact = true;
        r.min_clearance = c;
        r.pair_i = i;
        r.pair_j = j;
      }
    }
  }
  return r;
}

void ExpectSame(const SeparationReport& got, const SeparationReport& want) {
  EXPECT_EQ(got.exact, want.exact);
  EXPECT_EQ(got.min_clearance, want.min_clearance);
  EXPECT_EQ(got.pair_i, want.pair_i);
  EXPECT_EQ(got.pair_j, want.pair_j);
  EXPECT_EQ(got.penetrating_pairs, want.penetrating_pairs);
}

struct Spheres {
  std::vector<double> radii;
  std::vector<Vec3> centres;
};

// n spheres with radii in [r_min, r_max] uniformly in a box of half-width `half`.
Spheres RandomSpheres(std::mt19937& rng, int dim, int n, double half, double r_min, double r_max) {
  std::uniform_real_distribution<double> pos(-half, half), rad(r_min, r_max);
  Spheres s;
  for (int i = 0; i < n; ++i) {
    s.radii.push_back(rad(rng));
    s.centres.emplace_back(pos(rng), pos(rng), dim == 3 ? pos(rng) : 0.0);
  }
  return s;
}

class SeparationMonitorDimTest : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(Dims, SeparationMonitorDimTest, ::testing::Values(2, 3),
                         [](const auto& info) { return std::to_string(info.param) + "d"; });

TEST_P(SeparationMonitorDimTest, EqualsBruteForceOnRandomSets) {
  const int dim = GetParam();
  std::mt19937 rng(42 + dim);
  int penetrating_seen = 0, exact_seen = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial * 10;
    // dense enough that some sets interpenetrate, sparse enough that others do not
    const double half = (dim == 2 ? 2.0 * std::sqrt(n) : 1.5 * std::cbrt(n)) * (1 + trial % 3);
    const Spheres s = RandomSpheres(rng, dim, n, half, 0.1, 0.6);
    for (double margin : {0.05, 0.5, 3.0}) {
      SeparationMonitor monitor(s.radii, margin);
      const SeparationReport want = BruteForce(s.radii, s.centres, margin);
      SCOPED_TRACE(testing::Message() << "trial " << trial << " margin " << margin);
      ExpectSame(monitor.Check(s.centres), want);
      penetrating_seen += want.penetrating_pairs;
      exact_seen += want.exact;
    }
  }
  EXPECT_GT(penetrating_seen, 100);  // overlapping pairs were exercised
  EXPECT_GT(exact_seen, 20);
}

// A moving set: the tree is refitted, not rebuilt, on later calls.
TEST_P(SeparationMonitorDimTest, FollowsMovingSpheres) {
  const int dim = GetParam();
  std::mt19937 rng(5);
  Spheres s = RandomSpheres(rng, dim, 500, 15.0, 0.2, 0.5);
  SeparationMonitor monitor(s.radii, 0.3);
  std::normal_distribution<double> step(0.0, 0.2);
  for (int k = 0; k < 50; ++k) {
    for (Vec3& c : s.centres) c += Vec3(step(rng), step(rng), dim == 3 ? step(rng) : 0.0);
    if (k == 25) {  // one big jump: the tree must follow far moves too
      for (Vec3& c : s.centres) c *= 0.5;
    }
    SCOPED_TRACE(testing::Message() << "step " << k);
    ExpectSame(monitor.Check(s.centres), BruteForce(s.radii, s.centres, 0.3));
  }
}

TEST_P(SeparationMonitorDimTest, LargeSetEqualsBruteForce) {
  const int dim = GetParam();
  std::mt19937 rng(9);
  const Spheres s = RandomSpheres(rng, dim, 3000, dim == 2 ? 60.0 : 14.0, 0.2, 0.5);
  SeparationMonitor monitor(s.radii, 0.25);
  const SeparationReport want = BruteForce(s.radii, s.centres, 0.25);
  EXPECT_GT(want.penetrating_pairs, 0);
  ExpectSame(monitor.Check(s.centres), want);
}

TEST_P(SeparationMonitorDimTest, NoPairWithinMarginReportsAtLeastMargin) {
  const int dim = GetParam();
  // a grid with spacing 3, radii 1: every clearance is >= 1
  std::vector<double> radii;
  std::vector<Vec3> centres;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      for (int k = 0; k < (dim == 3 ? 3 : 1); ++k) {
        radii.push_back(1.0);
        centres.emplace_back(3.0 * i, 3.0 * j, 3.0 * k);
      }
    }
  }
  SeparationMonitor monitor(radii, 0.9);
  const SeparationReport r = monitor.Check(centres);
  EXPECT_FALSE(r.exact);
  EXPECT_EQ(r.min_clearance, 0.9);
  EXPECT_EQ(r.pair_i, -1);
  EXPECT_EQ(r.pair_j, -1);
  EXPECT_EQ(r.penetrating_pairs, 0);
  ExpectSame(r, BruteForce(radii, centres, 0.9));

  // exactly at the margin is not within it; just below is
  SeparationMonitor at(radii, 1.0);
  EXPECT_FALSE(at.Check(centres).exact);
  SeparationMonitor above(radii, 1.0 + 1e-12);
  const SeparationReport tie = above.Check(centres);
  EXPECT_TRUE(tie.exact);
  EXPECT_EQ(tie.min_clearance, 1.0);
  // all grid neighbours tie exactly: the smallest (i, j) wins
  EXPECT_EQ(tie.pair_i, 0);
  EXPECT_EQ(tie.pair_j, 1);
  ExpectSame(tie, BruteForce(radii, centres, 1.0 + 1e-12));
}

// The T-space check: radii 0 (points), clearance = distance between points.
TEST_P(SeparationMonitorDimTest, PointsOfRadiusZero) {
  const int dim = GetParam();
  std::mt19937 rng(17);
  for (int trial = 0; trial < 10; ++trial) {
    Spheres s = RandomSpheres(rng, dim, 300, 10.0, 0.0, 0.0);
    s.centres.push_back(s.centres[7]);  // two coincident points: clearance 0, not penetrating
    s.radii.push_back(0.0);
    for (double margin : {0.1, 0.5, 2.0}) {
      SeparationMonitor monitor(s.radii, margin);
      const SeparationReport r = monitor.Check(s.centres);
      ExpectSame(r, BruteForce(s.radii, s.centres, margin));
      EXPECT_TRUE(r.exact);
      EXPECT_EQ(r.min_clearance, 0.0);
      EXPECT_EQ(r.pair_i, 7);
      EXPECT_EQ(r.pair_j, 300);
      EXPECT_EQ(r.penetrating_pairs, 0);
    }
  }
  // two points at distance 0.4 with margin 0.5: exact distance
  const std::vector<double> radii = {0.0, 0.0};
  const std::vector<Vec3> centres = {Vec3::Zero(), Vec3(0.24, 0.32, 0.0)};
  SeparationMonitor monitor(radii, 0.5);
  EXPECT_DOUBLE_EQ(monitor.Check(centres).min_clearance, 0.4);
}

// The closed form Check uses agrees with fcl::distance on every separated candidate pair.
TEST_P(SeparationMonitorDimTest, ClosedFormAgreesWithFclDistance) {
  const int dim = GetParam();
  std::mt19937 rng(23);
  const Spheres s = RandomSpheres(rng, dim, 400, dim == 2 ? 12.0 : 5.0, 0.1, 0.6);
  SeparationMonitor monitor(s.radii, 1.0);
  const FclCrossCheck spheres = monitor.CrossCheckWithFclDistance(s.centres);
  EXPECT_GT(spheres.pairs, 100);
  EXPECT_LT(spheres.max_difference, 1e-12);
  // also for points (FCL spheres of radius 0)
  const std::vector<double> zero(s.radii.size(), 0.0);
  SeparationMonitor points(zero, 1.0);
  const FclCrossCheck p = points.CrossCheckWithFclDistance(s.centres);
  EXPECT_GT(p.pairs, 20);
  EXPECT_LT(p.max_difference, 1e-12);
}

TEST(SeparationMonitorTest, RepeatedChecksAreIdentical) {
  std::mt19937 rng(1);
  const Spheres s = RandomSpheres(rng, 2, 1000, 20.0, 0.2, 0.5);
  SeparationMonitor a(s.radii, 0.5), b(s.radii, 0.5);
  const SeparationReport first = a.Check(s.centres);
  ExpectSame(a.Check(s.centres), first);
  ExpectSame(b.Check(s.centres), first);
}

// The two broadphase paths (tree rebalanced on every check, or on every
// kRarelyRebalancedEvery-th) and the choice by N give the brute-force report, field for field,
// at every check of moving random and grid sets of N spheres around the size threshold; the grid
// puts neighbours at exactly the margin (not counted), just below it and just touching.
TEST(SeparationMonitorTest, BothRebalancePathsGiveIdenticalReportsAroundTheThreshold) {
  const int threshold = SeparationMonitor::kRarelyRebalancedMaxSpheres;
  EXPECT_EQ(SeparationMonitor::RebalanceEveryForSize(threshold),
            SeparationMonitor::kRarelyRebalancedEvery);
  EXPECT_EQ(SeparationMonitor::RebalanceEveryForSize(threshold + 1), 1);
  std::mt19937 rng(2026);
  int exact_seen = 0, penetrating_seen = 0, inexact_seen = 0;
  for (int n : {threshold - 1, threshold, threshold + 1}) {
    for (bool grid : {false, true}) {
      SCOPED_TRACE(testing::Message() << "n " << n << (grid ? " grid" : " random"));
      Spheres s;
      double margin;
      if (grid) {
        // radius 0.5 on a 1.5 m grid: neighbours' clearance is 0.5 = margin
        const int columns = static_cast<int>(std::ceil(std::sqrt(n)));
        for (int i = 0; i < n; ++i) {
          s.radii.push_back(0.5);
          s.centres.emplace_back(1.5 * (i % columns), 1.5 * (i / columns), 0.0);
        }
        margin = 0.5;
      } else {
        s = RandomSpheres(rng, 3, n, 1.6 * std::cbrt(n), 0.1, 0.5);
        margin = 0.3;
      }
      SeparationMonitor every(s.radii, margin, 1);
      SeparationMonitor rarely(s.radii, margin, SeparationMonitor::kRarelyRebalancedEvery);
      SeparationMonitor chosen(s.radii, margin);
      std::normal_distribution<double> step(0.0, grid ? 1e-9 : 0.05);
      for (int check = 0; check < 20; ++check) {
        SCOPED_TRACE(testing::Message() << "check " << check);
        const SeparationReport want = BruteForce(s.radii, s.centres, margin);
        ExpectSame(every.Check(s.centres), want);
        ExpectSame(rarely.Check(s.centres), want);
        ExpectSame(chosen.Check(s.centres), want);
        exact_seen += want.exact;
        inexact_seen += !want.exact;
        penetrating_seen += want.penetrating_pairs;
        // the grid stays exactly at the margin on the first check, then drifts by 1e-9 m;
        // every fifth check one grid pair touches
        for (Vec3& c : s.centres) c += Vec3(step(rng), step(rng), grid ? 0.0 : step(rng));
        if (grid && check % 5 == 3) s.centres[1] = s.centres[0] + Vec3(0.999999999, 0.0, 0.0);
      }
    }
  }
  EXPECT_GT(exact_seen, 60);
  EXPECT_GT(penetrating_seen, 20);
  EXPECT_GT(inexact_seen, 0);  // the grid's first check: every pair at the margin exactly
}

TEST(SeparationMonitorTest, FewerThanTwoSpheres) {
  SeparationMonitor none(std::vector<double>{}, 0.5);
  const SeparationReport r0 = none.Check(std::vector<Vec3>{});
  EXPECT_FALSE(r0.exact);
  EXPECT_EQ(r0.min_clearance, 0.5);
  SeparationMonitor one(std::vector<double>{1.0}, 0.5);
  const SeparationReport r1 = one.Check(std::vector<Vec3>{Vec3::Zero()});
  EXPECT_FALSE(r1.exact);
  EXPECT_EQ(r1.penetrating_pairs, 0);
}

TEST(SeparationMonitorTest, RejectsBadInput) {
  EXPECT_THROW(SeparationMonitor(std::vector<double>{1.0}, 0.0), std::invalid_argument);
  EXPECT_THROW(SeparationMonitor(std::vector<double>{1.0}, NAN), std::invalid_argument);
  EXPECT_THROW(SeparationMonitor(std::vector<double>{-1.0}, 1.0), std::invalid_argument);
  EXPECT_THROW(SeparationMonitor(std::vector<double>{1.0}, 1.0, -1), std::invalid_argument);
  SeparationMonitor monitor(std::vector<double>{1.0, 1.0}, 0.5);
  EXPECT_THROW(monitor.Check(std::vector<Vec3>{Vec3::Zero(), Vec3(NAN, 0, 0)}), std::domain_error);
}

TEST(SeparationMonitorDeathTest, WrongSpanSizeAborts) {
  SeparationMonitor monitor(std::vector<double>{1.0, 1.0}, 0.5);
  EXPECT_DEATH(monitor.Check(std::vector<Vec3>{Vec3::Zero()}), "centres must have size");
}

}  // namespace
}  // namespace rt
