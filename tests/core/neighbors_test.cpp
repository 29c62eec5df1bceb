// Tests for core/neighbors: NeighborGrid::Find equals a brute-force search on random point
// sets in 2D and 3D (sparse to dense, negative, huge and far-apart coordinates, duplicates,
// points exactly at the radius, cells that alias modulo 2^21, empty and single-point sets),
// with each list sorted ascending, symmetric and without self; storage is reused across calls.
// Lists kept across calls (the skin): moving sets over many calls equal brute force and a
// fresh grid at every call, and motions at the edge of the displacement bound.
#include "core/neighbors.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <vector>

#include "tests/core/test_util.h"

namespace rt {
namespace {

/// N_i = { j != i : |p_j - p_i| <= radius } by checking every pair, with the same arithmetic.
std::vector<std::vector<int>> BruteForce(const std::vector<Vec3>& p, double radius, int dim) {
  const int n = static_cast<int>(p.size());
  std::vector<std::vector<int>> out(n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      double d2 = 0.0;
      for (int k = 0; k < dim; ++k) d2 += (p[j][k] - p[i][k]) * (p[j][k] - p[i][k]);
      if (d2 <= radius * radius) out[i].push_back(j);
    }
  return out;
}

/// Finds with `grid` and compares with brute force; returns the number of neighbour entries.
size_t ExpectMatchesBruteForce(NeighborGrid& grid, const std::vector<Vec3>& points, double radius,
                               int dim, const ParallelFor& parallel = SerialFor) {
  NeighborList list;
  grid.Find(points, radius, dim, list, parallel);
  const auto expected = BruteForce(points, radius, dim);
  const int n = static_cast<int>(points.size());
  EXPECT_EQ(list.size(), n);
  EXPECT_EQ(static_cast<int>(list.offsets.size()), n + 1);
  if (list.size() != n) return 0;
  EXPECT_EQ(list.offsets.front(), 0);
  EXPECT_EQ(list.offsets.back(), static_cast<int>(list.indices.size()));
  size_t total = 0;
  for (int i = 0; i < n; ++i) {
    const auto row = list.Of(i);
    const std::vector<int> got(row.begin(), row.end());
    EXPECT_EQ(got, expected[i]) << "point " << i << " of " << n;  // same set, ascending
    for (size_t k = 1; k < got.size(); ++k) EXPECT_LT(got[k - 1], got[k]);
    for (int j : got) {
      EXPECT_NE(j, i);
      // symmetric
      const auto other = list.Of(j);
      EXPECT_TRUE(std::binary_search(other.begin(), other.end(), i));
    }
    total += got.size();
  }
  // the other path (brute force against the grid) gives the same lists, entry for entry
  NeighborGrid other;
  other.set_brute_force_max_points(grid.brute_force_max_points() >= n ? 0 : n);
  NeighborList other_list;
  other.Find(points, radius, dim, other_list);
  EXPECT_EQ(other_list.offsets, list.offsets);
  EXPECT_EQ(other_list.indices, list.indices);
  return total;
}

std::vector<Vec3> RandomPoints(SplitMix64& rng, int n, const Vec3& lo, double side, int dim) {
  std::vector<Vec3> p(n, Vec3::Zero());
  for (Vec3& x : p) {
    for (int k = 0; k < dim; ++k) x[k] = lo[k] + side * rng.Uniform();
    if (dim == 2) x.z() = rng.Uniform(-100.0, 100.0);  // ignored in 2D
  }
  return p;
}

TEST(NeighborGrid, MatchesBruteForceOnRandomSets) {
  SplitMix64 rng(42);
  NeighborGrid grid;  // one grid for every call: storage reuse must not leak state
  for (const int dim : {2, 3}) {
    for (const int n : {2, 3, 17, 150, 700}) {
      for (const double radius : {0.05, 0.7, 3.0}) {
        for (const double density : {0.01, 0.5, 5.0, 50.0}) {  // points per radius^dim
          const double side = radius * std::pow(n / density, 1.0 / dim);
          const Vec3 lo(-0.5 * side - 3.0, -side - 0.1, -0.3 * side);  // negative coordinates
          const auto points = RandomPoints(rng, n, lo, side, dim);
          SCOPED_TRACE(::testing::Message() << "dim " << dim << ", n " << n << ", radius " << radius
                                            << ", density " << density);
          ExpectMatchesBruteForce(grid, points, radius, dim);
        }
      }
    }
  }
}

// Scanning chunks of points (as the simulator's threads do) gives the very same lists.
TEST(NeighborGrid, ChunkedScanEqualsSerialScan) {
  SplitMix64 rng(7);
  for (const int dim : {2, 3}) {
    const auto points = RandomPoints(rng, 900, Vec3(-4.0, -4.0, -4.0), 8.0, dim);
    NeighborGrid serial_grid, chunked_grid;
    NeighborList serial, chunked;
    serial_grid.Find(points, 0.6, dim, serial);
    for (const int chunks : {2, 3, 7, 64}) {
      chunked_grid.Find(points, 0.6, dim, chunked, test::ChunkedFor(chunks));
      EXPECT_EQ(serial.offsets, chunked.offsets) << "chunks " << chunks;
      EXPECT_EQ(serial.indices, chunked.indices) << "chunks " << chunks;
    }
  }
}

TEST(NeighborGrid, DenseSetsHaveManyNeighbours) {
  // guards against a comparison that passes because nothing is found
  SplitMix64 rng(5);
  NeighborGrid grid;
  for (const int dim : {2, 3}) {
    const auto points = RandomPoints(rng, 400, Vec3(-1.0, -1.0, -1.0), 2.0, dim);
    const size_t total = ExpectMatchesBruteForce(grid, points, 0.5, dim);
    EXPECT_GT(total, 400u * 10u) << "dim " << dim;
  }
}

TEST(NeighborGrid, EmptyAndSinglePoint) {
  NeighborGrid grid;
  NeighborList list;
  list.indices = {1, 2, 3};  // stale content must be cleared
  list.offsets = {0, 3};
  grid.Find(std::vector<Vec3>{}, 1.0, 2, list);
  EXPECT_EQ(list.size(), 0);
  EXPECT_TRUE(list.indices.empty());
  grid.Find(std::vector<Vec3>{Vec3(1.0, 2.0, 3.0)}, 1.0, 3, list);
  EXPECT_EQ(list.size(), 1);
  EXPECT_TRUE(list.Of(0).empty());
  EXPECT_TRUE(list.indices.empty());
}

TEST(NeighborGrid, InclusiveRadiusDuplicatesAndLattice) {
  NeighborGrid grid;
  for (const int dim : {2, 3}) {
    // a lattice with spacing exactly the radius: the 2*dim axis neighbours are at distance
    // exactly radius (included), diagonals are not
    std::vector<Vec3> lattice;
    const int side = dim == 2 ? 12 : 6;
    for (int a = 0; a < side; ++a)
      for (int b = 0; b < side; ++b)
        for (int c = 0; c < (dim == 3 ? side : 1); ++c)
          lattice.push_back(0.25 * Vec3(a - 5.0, b - 3.0, dim == 3 ? c - 2.0 : 0.0));
    NeighborList list;
    ExpectMatchesBruteForce(grid, lattice, 0.25, dim);
    grid.Find(lattice, 0.25, dim, list);
    // an interior point has exactly 2 dim neighbours
    const int interior = dim == 2 ? 3 * side + 3 : (3 * side + 3) * side + 3;
    EXPECT_EQ(static_cast<int>(list.Of(interior).size()), 2 * dim);

    // duplicates are neighbours of each other (distance 0)
    std::vector<Vec3> dup(5, Vec3(-7.3, 2.2, 0.1));
    dup.push_back(Vec3(100.0, 100.0, 100.0));
    ExpectMatchesBruteForce(grid, dup, 0.1, dim);
    grid.Find(dup, 0.1, dim, list);
    EXPECT_EQ(list.Of(0).size(), 4u);
    EXPECT_TRUE(list.Of(5).empty());
  }
}

TEST(NeighborGrid, FarApartAndHugeCoordinates) {
  SplitMix64 rng(9);
  NeighborGrid grid;
  for (const int dim : {2, 3}) {
    // clusters separated by huge distances: cell coordinates far beyond 2^21 (they alias
    // modulo 2^21 in the key; the distance check must remove the aliases)
    std::vector<Vec3> points;
    for (const double offset : {-3e9, -1e6, 0.0, 5e7, 4e11}) {
      for (int k = 0; k < 30; ++k) {
        Vec3 p = Vec3::Constant(offset) + testing::RandomVec(rng, -2.0, 2.0, dim);
        if (dim == 2) p.z() = 0.0;
        points.push_back(p);
      }
    }
    SCOPED_TRACE(::testing::Message() << "dim " << dim);
    ExpectMatchesBruteForce(grid, points, 1.0, dim);

    // cells that alias exactly: x differs by 2^21 cells
    const double radius = 0.5;
    const double period = radius * static_cast<double>(1 << 21);
    std::vector<Vec3> alias = {Vec3(0.1, 0.1, 0.1), Vec3(0.1 + period, 0.1, 0.1),
                               Vec3(0.2 + period, 0.1 + period, 0.1), Vec3(0.3, 0.2, 0.1)};
    ExpectMatchesBruteForce(grid, alias, radius, dim);

    // huge magnitudes, up to and beyond the int64 range of cell indices
    for (const double magnitude : {1e15, 1e18, 1e25, 1e300}) {
      std::vector<Vec3> huge;
      for (int k = 0; k < 20; ++k) {
        Vec3 p = Vec3::Zero();
        for (int a = 0; a < dim; ++a) p[a] = (k % 2 == 0 ? 1.0 : -1.0) * magnitude;
        huge.push_back(p + testing::RandomVec(rng, 0.0, 3.0 * magnitude * 1e-16 + 3.0, dim));
      }
      huge.push_back(Vec3::Zero());
      SCOPED_TRACE(::testing::Message() << "magnitude " << magnitude);
      ExpectMatchesBruteForce(grid, huge, 2.0, dim);
      // a radius of the coordinates' order (while its square stays finite)
      if (magnitude < 1e100) ExpectMatchesBruteForce(grid, huge, 1e-3 * magnitude, dim);
    }
    // a tiny radius: cell indices overflow int64 for ordinary coordinates
    std::vector<Vec3> fine = {Vec3(1.0, 2.0, 3.0), Vec3(1.0 + 1e-300, 2.0, 3.0),
                              Vec3(-1.0, 2.0, 3.0)};
    ExpectMatchesBruteForce(grid, fine, 1e-299, dim);
  }
}

TEST(NeighborGrid, NonFinitePointsHaveNoNeighbours) {
  NeighborGrid grid;
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Vec3> points = {Vec3(0.0, 0.0, 0.0),  Vec3(std::nan(""), 0.0, 0.0),
                                    Vec3(0.1, 0.0, 0.0),  Vec3(inf, 0.0, 0.0),
                                    Vec3(-inf, 1.0, 0.0), Vec3(0.0, 0.2, 0.0)};
  for (const int dim : {2, 3}) {
    ExpectMatchesBruteForce(grid, points, 0.5, dim);
    NeighborList list;
    grid.Find(points, 0.5, dim, list);
    EXPECT_TRUE(list.Of(1).empty());
    EXPECT_TRUE(list.Of(3).empty());
    EXPECT_EQ(std::vector<int>(list.Of(0).begin(), list.Of(0).end()), (std::vector<int>{2, 5}));
  }
}

TEST(NeighborGrid, TwoDimensionsIgnoreZ) {
  NeighborGrid grid;
  NeighborList list;
  const std::vector<Vec3> points = {Vec3(0.0, 0.0, 0.0), Vec3(0.5, 0.0, 100.0),
                                    Vec3(0.0, 0.5, -50.0)};
  grid.Find(points, 1.0, 2, list);
  EXPECT_EQ(std::vector<int>(list.Of(0).begin(), list.Of(0).end()), (std::vector<int>{1, 2}));
  grid.Find(points, 1.0, 3, list);
  EXPECT_TRUE(list.Of(0).empty());
}

// One dimension: both paths test x alone (the sweep used to add y's difference whatever dim)
TEST(NeighborGrid, OneDimensionUsesXAlone) {
  SplitMix64 rng(5);
  for (const int n : {2, 40, 300}) {
    SCOPED_TRACE(::testing::Message() << "n " << n);
    std::vector<Vec3> points = RandomPoints(rng, n, Vec3(-1.0, 0.0, 0.0), 4.0, 1);
    for (Vec3& p : points) p.y() = rng.Uniform(-100.0, 100.0);  // ignored in 1D
    for (const int threshold : {0, 1 << 30}) {
      NeighborGrid grid;
      grid.set_brute_force_max_points(threshold);
      const size_t entries = ExpectMatchesBruteForce(grid, points, 0.3, 1);
      if (n >= 40) {
        EXPECT_GT(entries, 0u);
      }
    }
  }
}

TEST(NeighborGrid, BothPathsOnEverySizeAroundTheThreshold) {
  // the grid and the all-pairs check, each at every size around the default threshold, on
  // lattices whose neighbours sit exactly at the radius and on random sets
  SplitMix64 rng(21);
  for (const int dim : {2, 3})
    for (const int n : {1, 2, 48, 49, NeighborGrid::kBruteForceMaxPoints,
                        NeighborGrid::kBruteForceMaxPoints + 1, 300}) {
      SCOPED_TRACE(::testing::Message() << "dim " << dim << " n " << n);
      for (const int threshold : {0, NeighborGrid::kBruteForceMaxPoints, 1 << 30}) {
        NeighborGrid grid;
        grid.set_brute_force_max_points(threshold);
        ExpectMatchesBruteForce(grid, RandomPoints(rng, n, Vec3(-1.0, -1.0, -1.0), 3.0, dim), 0.5,
                                dim);
        std::vector<Vec3> lattice;
        for (int k = 0; k < n; ++k)
          lattice.push_back(
              Vec3(0.25 * (k % 7), 0.25 * ((k / 7) % 7), dim == 3 ? 0.25 * (k / 49) : 0.0));
        const size_t entries = ExpectMatchesBruteForce(grid, lattice, 0.25, dim);
        if (n > 1) {
          EXPECT_GT(entries, 0u);  // lattice neighbours at exactly the radius
        }
      }
    }
}

TEST(NeighborGrid, ReusedGridShrinksAndGrows) {
  SplitMix64 rng(1);
  NeighborGrid grid;
  for (const int n : {500, 3, 0, 50, 1, 800, 2}) {
    const auto points = RandomPoints(rng, n, Vec3(-2.0, -2.0, -2.0), 4.0, 3);
    SCOPED_TRACE(::testing::Message() << "n " << n);
    ExpectMatchesBruteForce(grid, points, 0.6, 3);
  }
}

TEST(NeighborGrid, SweepFollowsMovingPointsAcrossCalls) {
  // the small-set path keeps its x order between calls: points that move (and overtake each
  // other), share an x, turn NaN, and a set that grows and shrinks, all with one grid
  SplitMix64 rng(31);
  for (const int dim : {2, 3}) {
    NeighborGrid grid;
    std::vector<Vec3> points = RandomPoints(rng, 40, Vec3::Zero(), 4.0, dim);
    for (int call = 0; call < 80; ++call) {
      SCOPED_TRACE(::testing::Message() << "dim " << dim << " call " << call);
      for (Vec3& p : points) p += testing::RandomVec(rng, -0.3, 0.3, dim);
      if (call % 7 == 0) points[3][0] = points[5][0] = points[9][0];  // a column of equal x
      if (call % 11 == 0) points[12][0] = std::nan("");
      if (call % 11 == 1 && std::isnan(points[12][0])) points[12][0] = 1.0;
      if (call % 13 == 0) points.push_back(testing::RandomVec(rng, 0.0, 4.0, dim));
      if (call % 17 == 0) points.pop_back();
      ExpectMatchesBruteForce(grid, points, 0.6, dim);
    }
  }
}

/// Find with `grid` (which may reuse its kept lists) equals brute force, the other path and a
/// fresh grid of the same path (which searches afresh).
void ExpectKeptListsMatch(NeighborGrid& grid, const std::vector<Vec3>& points, double radius,
                          int dim, const ParallelFor& parallel = SerialFor) {
  ExpectMatchesBruteForce(grid, points, radius, dim,
                          parallel);  // the moved points: the path tested
  NeighborList kept, fresh;
  grid.Find(points, radius, dim, kept, parallel);  // a second call on the same points: a reuse
  NeighborGrid fresh_grid;
  fresh_grid.set_brute_force_max_points(grid.brute_force_max_points());
  fresh_grid.set_skin_fraction(0.0);
  fresh_grid.Find(points, radius, dim, fresh);
  EXPECT_EQ(kept.offsets, fresh.offsets);
  EXPECT_EQ(kept.indices, fresh.indices);
}

TEST(NeighborGridSkin, MovingSetsEqualBruteForceAtEveryCall) {
  // small random steps (most calls reuse the kept lists), a point jumping far now and then, a
  // point turning NaN and back, the set growing and shrinking, the radius changing; the sweep
  // sizes and the grid sizes, 2D and 3D, serial and in chunks
  SplitMix64 rng(77);
  for (const int dim : {2, 3})
    for (const int n : {40, 400}) {
      for (const int chunks : {1, 5}) {
        SCOPED_TRACE(::testing::Message() << "dim " << dim << " n " << n << " chunks " << chunks);
        const ParallelFor parallel = chunks == 1 ? SerialFor : test::ChunkedFor(chunks);
        NeighborGrid grid;
        ASSERT_GT(grid.skin_fraction(), 0.0);
        const double side = dim == 2 ? 0.3 * std::sqrt(n) : 0.3 * std::cbrt(n);
        std::vector<Vec3> points = RandomPoints(rng, n, Vec3::Zero(), side, dim);
        double radius = 0.5;
        for (int call = 0; call < 120; ++call) {
          SCOPED_TRACE(::testing::Message() << "call " << call);
          // steps up to 0.4% of the radius: several calls between builds
          for (Vec3& p : points) p += testing::RandomVec(rng, -0.002, 0.002, dim);
          if (call % 9 == 4) points[7] += testing::RandomVec(rng, -0.5, 0.5, dim);  // a jump
          if (call % 23 == 10) points[11][dim - 1] = std::nan("");
          if (call % 23 == 12) points[11][dim - 1] = 0.5 * side;
          if (call % 31 == 15) points.push_back(testing::RandomVec(rng, 0.0, side, dim));
          if (call % 31 == 25) points.pop_back();
          if (call == 60) radius = 0.45;
          if (call == 90) radius = 0.5;
          ExpectKeptListsMatch(grid, points, radius, dim, parallel);
        }
        // both kinds of call happened: beyond the 120 second calls (always reuses), most of the
        // first calls on moved points reused the lists too
        EXPECT_GT(grid.reuses(), 120 + 60);
        EXPECT_GT(grid.builds(), 12);
      }
    }
}

/// Calls check(dim, pairs, parallel) in 2D and 3D, for each count of point pairs, serially and
/// in 5 chunks, each under a trace naming the case.
template <class Check>
void ForEachPairCase(std::initializer_list<int> pair_counts, Check check) {
  for (const int dim : {2, 3})
    for (const int pairs : pair_counts)
      for (const int chunks : {1, 5}) {
        SCOPED_TRACE(::testing::Message()
                     << "dim " << dim << " pairs " << pairs << " chunks " << chunks);
        check(dim, pairs, chunks == 1 ? SerialFor : test::ChunkedFor(chunks));
      }
}

TEST(NeighborGridSkin, PointsMovedOntoTheRadius) {
  // pairs (2m, 2m + 1) at 0.25 + 2^-7 apart, then the second moved to exactly 0.25 apart
  // (d2 == radius^2, included): a displacement of 2^-7 within the bound (0.495 s, s = 0.2 x 0.25
  // = 0.05), so the second call filters the kept candidates; serial and in chunks
  ForEachPairCase({20, 200}, [](int dim, int pairs, const ParallelFor& parallel) {
    std::vector<Vec3> points;
    for (int m = 0; m < pairs; ++m) {
      const Vec3 base(m % 10, m / 10, dim == 3 ? 1.0 : 0.0);
      points.push_back(base);
      points.push_back(base + Vec3(0.25 + 0.0078125, 0.0, 0.0));
    }
    NeighborGrid grid;
    NeighborList list;
    grid.Find(points, 0.25, dim, list, parallel);
    EXPECT_EQ(list.indices.size(), 0u);
    for (int m = 0; m < pairs; ++m) points[2 * m + 1][0] -= 0.0078125;
    const long reuses = grid.reuses();
    ExpectMatchesBruteForce(grid, points, 0.25, dim, parallel);
    EXPECT_EQ(grid.reuses(), reuses + 1);
    grid.Find(points, 0.25, dim, list, parallel);
    ASSERT_EQ(list.indices.size(), 2u * pairs);
    EXPECT_EQ(std::vector<int>(list.Of(0).begin(), list.Of(0).end()), (std::vector<int>{1}));
    // and away again, beyond the radius by one ulp
    for (int m = 0; m < pairs; ++m)
      points[2 * m + 1][0] = std::nextafter(points[2 * m + 1][0], 100.0);
    ExpectMatchesBruteForce(grid, points, 0.25, dim, parallel);
    grid.Find(points, 0.25, dim, list, parallel);
    EXPECT_EQ(list.indices.size(), 0u);
  });
}

TEST(NeighborGridSkin, MotionsAtTheEdgeOfTheBound) {
  // pairs 0.5 + 1.05 s apart (s = the skin: not even candidates), moved towards each other.
  // Each by 0.6 s: each moved less than the skin but more than half of it, and the pair is now
  // within the radius: only a build finds it (a bound of s instead of s / 2, or none, would
  // reuse the lists and miss it). Each by 0.49 s (within the bound): the lists are reused and
  // the pair stays out (0.5 + 0.07 s apart). One point by 1.2 s: a build again.
  const double radius = 0.5;
  ForEachPairCase({30, 150}, [radius](int dim, int pairs, const ParallelFor& parallel) {
    NeighborGrid grid;
    const double s = grid.skin_fraction() * radius;
    auto place = [&](double each_a, double each_b) {
      std::vector<Vec3> points;
      for (int m = 0; m < pairs; ++m) {
        const Vec3 base(3.0 * (m % 12), 3.0 * (m / 12), dim == 3 ? -2.0 : 0.0);
        points.push_back(base + Vec3(each_a, 0.0, 0.0));
        points.push_back(base + Vec3(radius + 1.05 * s - each_b, 0.0, 0.0));
      }
      return points;
    };
    NeighborList list;
    grid.Find(place(0.0, 0.0), radius, dim, list, parallel);
    EXPECT_EQ(list.indices.size(), 0u);
    long builds = grid.builds(), reuses = grid.reuses();
    grid.Find(place(0.6 * s, 0.6 * s), radius, dim, list, parallel);
    EXPECT_EQ(grid.builds(), builds + 1);
    EXPECT_EQ(list.indices.size(), 2u * pairs);
    ExpectMatchesBruteForce(grid, place(0.6 * s, 0.6 * s), radius, dim, parallel);

    NeighborGrid edge;
    edge.Find(place(0.0, 0.0), radius, dim, list, parallel);
    builds = edge.builds();
    reuses = edge.reuses();
    edge.Find(place(0.49 * s, 0.49 * s), radius, dim, list, parallel);
    EXPECT_EQ(edge.reuses(), reuses + 1);
    EXPECT_EQ(edge.builds(), builds);
    EXPECT_EQ(list.indices.size(), 0u);
    ExpectMatchesBruteForce(edge, place(0.49 * s, 0.49 * s), radius, dim, parallel);
    edge.Find(place(0.49 * s, 1.2 * s), radius, dim, list, parallel);
    EXPECT_EQ(edge.builds(), builds + 1);
    EXPECT_EQ(list.indices.size(), 2u * pairs);
  });
}

TEST(NeighborGridSkin, ZeroSkinSearchesEveryCall) {
  SplitMix64 rng(3);
  for (const int n : {50, 500}) {
    NeighborGrid grid;
    grid.set_skin_fraction(0.0);
    auto points = RandomPoints(rng, n, Vec3::Zero(), 5.0, 2);
    for (int call = 0; call < 5; ++call) ExpectMatchesBruteForce(grid, points, 0.5, 2);
    EXPECT_EQ(grid.reuses(), 0);
    // a copy keeps the setting but none of the lists
    NeighborGrid copy = grid;
    EXPECT_EQ(copy.skin_fraction(), 0.0);
    NeighborGrid with_skin;
    NeighborList list;
    with_skin.Find(points, 0.5, 2, list);
    NeighborGrid copied = with_skin;
    copied.Find(points, 0.5, 2, list);
    EXPECT_EQ(copied.reuses(), 0);
    with_skin.Find(points, 0.5, 2, list);
    EXPECT_EQ(with_skin.reuses(), 1);
  }
}

TEST(NeighborGridSkin, NoListsKeptWhereTheBoundCouldUnderflow) {
  // a radius so small that the squared bound would be subnormal or zero (a displacement of
  // 1e-170 would square to 0): no lists are kept, every call searches
  for (const int n : {50, 300}) {
    NeighborGrid grid;
    std::vector<Vec3> points(n, Vec3::Zero());
    // pairs 1.5e-300 apart (their d2 underflows to 0: neighbours), the pairs 1e-150 apart
    for (int k = 0; k < n; ++k) points[k] = Vec3(1e-150 * (k / 2) + 1.5e-300 * (k % 2), 0.0, 0.0);
    for (int call = 0; call < 3; ++call) {
      ExpectMatchesBruteForce(grid, points, 2e-300, 2);
      for (Vec3& p : points) p.x() += 1e-170;
    }
    EXPECT_EQ(grid.reuses(), 0);
    EXPECT_EQ(grid.builds(), 3);
  }
}

TEST(NeighborGridSkin, NoListsKeptInOneDimension) {
  // the filter tests 2 or 3 components: with dim 1 (the grid path) every call searches
  SplitMix64 rng(12);
  NeighborGrid grid;
  auto points = RandomPoints(rng, 300, Vec3::Zero(), 30.0, 2);  // y differs, ignored in 1D
  NeighborList list;
  for (int call = 0; call < 3; ++call) {
    grid.Find(points, 0.5, 1, list);
    const auto expected = BruteForce(points, 0.5, 1);
    for (int i = 0; i < 300; ++i)
      EXPECT_EQ(std::vector<int>(list.Of(i).begin(), list.Of(i).end()), expected[i]);
    for (Vec3& p : points) p.x() += 1e-4;
  }
  EXPECT_EQ(grid.reuses(), 0);
}

}  // namespace
}  // namespace rt
