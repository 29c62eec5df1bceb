#include "core/neighbors.h"

#include <algorithm>
#include <atomic>
#include <cmath>

namespace rt {
namespace {

constexpr int kBits = 21;
constexpr int64_t kMask = (int64_t{1} << kBits) - 1;

/// Packs three cell coordinates into one key. Coordinates wrap modulo 2^21: two far cells may
/// share a key, which only adds candidates (every candidate is checked by distance).
uint64_t PackCell(int64_t cx, int64_t cy, int64_t cz) {
  return (static_cast<uint64_t>(cx & kMask) << (2 * kBits)) |
         (static_cast<uint64_t>(cy & kMask) << kBits) | static_cast<uint64_t>(cz & kMask);
}

uint64_t Hash(uint64_t key) {
  // SplitMix64 finaliser
  key ^= key >> 30;
  key *= 0xbf58476d1ce4e5b9ULL;
  key ^= key >> 27;
  key *= 0x94d049bb133111ebULL;
  key ^= key >> 31;
  return key;
}

/// The search's distance test: sum over k < kDim of (b_k - a_k)^2 in order of k, from 0.0
/// (the same value for (a, b) and (b, a): negation is exact).
template <int kDim>
double Distance2(const Vec3& a, const Vec3& b) {
  double d2 = 0.0;
  for (int k = 0; k < kDim; ++k) d2 += (b[k] - a[k]) * (b[k] - a[k]);
  return d2;
}

}  // namespace

int NeighborGrid::Lookup(uint64_t key) const {
  const size_t mask = table_.size() - 1;
  for (size_t slot = Hash(key) & mask;; slot = (slot + 1) & mask) {
    const Slot& s = table_[slot];
    if (s.begin < 0) return -1;
    if (s.key == key) return static_cast<int>(slot);
  }
}

void NeighborGrid::Find(std::span<const Vec3> points, double radius, int dim, NeighborList& out,
                        const ParallelFor& parallel) {
  const int n = static_cast<int>(points.size());
  const bool sweep = n <= brute_force_max_points_;
  // The skin s = skin_fraction * radius. The build keeps every pair whose computed d2 is
  // <= (radius + s)^2; a later call reuses these candidates while every point's computed
  // squared displacement since the build is <= (0.495 s)^2. A pair left out at the build was
  // more than radius + s apart, so it is now more than radius + s - 2 * 0.495 s = radius +
  // 0.01 s apart: the 1% margin covers the relative rounding (a few 1e-16) of the differences,
  // squares and sums, which are all relative as long as no square is subnormal, so no pair
  // whose computed d2 is <= radius^2 is missing from the candidates, and the filter's test is
  // the search's own test. The conditions below keep the squares far from underflow and
  // (radius + s)^2 finite, and the margin far above the rounding; outside them, no lists are
  // kept. NaN or infinite coordinates give a NaN or infinite displacement: a build.
  const double skin = skin_fraction_ * radius;
  const double search_radius = radius + skin;
  const double bound = 0.5 * 0.99 * skin;
  const double smallest = std::min(radius, bound);
  const bool use_skin = n > 1 && (dim == 2 || dim == 3) && skin_fraction_ >= 1e-6 &&
                        smallest * smallest >= 1e-270 &&
                        std::isfinite(search_radius * search_radius);
  if (!use_skin) {
    kept_valid_ = false;
    ++builds_;
    Search(points, radius, dim, out, parallel);
    return;
  }
  const double radius2 = radius * radius;
  if (kept_valid_ && kept_points_.size() == static_cast<size_t>(n) && dim == kept_dim_ &&
      radius == kept_radius_) {
    if (Filter(points, radius2, dim, /*check=*/true, out, parallel)) {
      ++reuses_;
      return;
    }
  }
  ++builds_;
  Search(points, search_radius, dim, candidates_, parallel);
  // room for the candidates to grow (the swarm contracting) without allocating at each build:
  // twice the count when it comes within 4/5 of the capacity, all pairs for a sweep's few points
  // (at most kBruteForceMaxPoints: 36,672 entries)
  const size_t count = candidates_.indices.size();
  if (count + count / 4 > candidates_.indices.capacity()) {
    const size_t all = static_cast<size_t>(n) * static_cast<size_t>(n - 1);
    candidates_.indices.reserve(
        sweep && n <= kBruteForceMaxPoints ? all : 2 * count + static_cast<size_t>(n));
  }
  staged_.reserve(candidates_.indices.capacity());
  staged_.resize(count);
  out.indices.reserve(candidates_.indices.capacity());  // the kept lists fit in it too
  kept_points_.assign(points.begin(), points.end());
  kept_dim_ = dim;
  kept_radius_ = radius;
  kept_bound2_ = bound * bound;
  kept_valid_ = true;
  Filter(points, radius2, dim, /*check=*/false, out, parallel);
}

bool NeighborGrid::Filter(std::span<const Vec3> points, double radius2, int dim, bool check,
                          NeighborList& out, const ParallelFor& parallel) {
  const int n = static_cast<int>(points.size());
  out.offsets.assign(n + 1, 0);
  int* counts = out.offsets.data() + 1;  // counts first, offsets after the prefix sum
  const Vec3* p = points.data();
  const Vec3* p0 = kept_points_.data();
  const int* cand_offsets = candidates_.offsets.data();
  const int* cand = candidates_.indices.data();
  int* staged = staged_.data();
  const double bound2 = kept_bound2_;
  std::atomic<bool> moved{false};
  // whether points [begin, end) all moved less than the bound since the build
  auto within_bound = [&]<int kDim>(int begin, int end) {
    for (int i = begin; i < end; ++i) {
      double d2 = 0.0;
      for (int k = 0; k < kDim; ++k) {
        const double d = p[i][k] - p0[i][k];
        d2 += d * d;
      }
      if (!(d2 <= bound2)) return false;
    }
    return true;
  };
  // the distance test is the search's, term by term (dim fixed at compile time), into staged_
  // at the candidates' offsets. On one thread each pair is tested once, j > i, and entered in
  // both rows: (p_j - p_i)_k^2 == (p_i - p_j)_k^2 bit for bit, the candidate rows are
  // symmetric, and row j receives its i < j in ascending order before its own j' > j. In
  // chunks, each chunk checks its own points, then tests its rows in full.
  auto serial = [&]<int kDim>() {
    if (check && !within_bound.template operator()<kDim>(0, n)) return false;
    for (int i = 0; i < n; ++i) {
      const Vec3& a = p[i];
      const int* row_end = cand + cand_offsets[i + 1];
      for (const int* e = std::upper_bound(cand + cand_offsets[i], row_end, i); e < row_end; ++e) {
        const int j = *e;
        if (Distance2<kDim>(a, p[j]) <= radius2) {
          staged[cand_offsets[i] + counts[i]++] = j;
          staged[cand_offsets[j] + counts[j]++] = i;
        }
      }
    }
    return true;
  };
  auto chunk = [&]<int kDim>(int begin, int end) {
    if (check) {
      if (!within_bound.template operator()<kDim>(begin, end))
        moved.store(true, std::memory_order_relaxed);
      if (moved.load(std::memory_order_relaxed)) return;
    }
    for (int i = begin; i < end; ++i) {
      const Vec3& a = p[i];
      int w = cand_offsets[i];
      for (int e = cand_offsets[i]; e < cand_offsets[i + 1]; ++e) {
        const int j = cand[e];
        if (Distance2<kDim>(a, p[j]) <= radius2) staged[w++] = j;
      }
      counts[i] = w - cand_offsets[i];
    }
  };
  if (parallel.run == nullptr) {
    if (!(dim == 3 ? serial.template operator()<3>() : serial.template operator()<2>()))
      return false;
  } else {
    if (dim == 3)
      parallel(n, [&](int begin, int end) { chunk.template operator()<3>(begin, end); });
    else
      parallel(n, [&](int begin, int end) { chunk.template operator()<2>(begin, end); });
    if (moved.load(std::memory_order_relaxed)) return false;
  }

  for (int i = 0; i < n; ++i) out.offsets[i + 1] += out.offsets[i];
  out.indices.resize(out.offsets[n]);
  int* indices = out.indices.data();
  const int* offsets = out.offsets.data();
  parallel(n, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const int* from = staged + cand_offsets[i];
      int* to = indices + offsets[i];
      for (int k = 0, size = offsets[i + 1] - offsets[i]; k < size; ++k) to[k] = from[k];
    }
  });
  return true;
}

void NeighborGrid::Search(std::span<const Vec3> points, double radius, int dim, NeighborList& out,
                          const ParallelFor& parallel) {
  const int n = static_cast<int>(points.size());
  out.offsets.assign(n + 1, 0);
  if (n == 0) {
    out.indices.clear();
    return;
  }
  if (n <= brute_force_max_points_) {
    FindBruteForce(points, radius * radius, dim, out);
    return;
  }
  FindGrid(points, radius, dim, out, parallel);
}

void NeighborGrid::FindGrid(std::span<const Vec3> points, double radius, int dim, NeighborList& out,
                            const ParallelFor& parallel) {
  const int n = static_cast<int>(points.size());
  const double inv_cell = 1.0 / radius;
  const double radius2 = radius * radius;

  // cell of every point, then the points sorted by cell (ties by index: deterministic)
  point_key_.resize(n);
  sorted_.resize(n);
  cells_.resize(n);
  for (int i = 0; i < n; ++i) {
    std::array<int64_t, 3> c{0, 0, 0};
    for (int k = 0; k < dim; ++k) {
      // clamp before the cast (an out-of-range double-to-int cast is undefined, and so is the
      // c + 1 of the scan below at the int64 limits); clamping keeps adjacent cells adjacent,
      // so far points only share cells, which adds candidates that the distance check removes
      constexpr double kMaxCell = 4.0e18;
      c[k] = static_cast<int64_t>(
          std::fmax(-kMaxCell, std::fmin(kMaxCell, std::floor(points[i][k] * inv_cell))));
    }
    cells_[i] = c;
    point_key_[i] = PackCell(c[0], c[1], c[2]);
    sorted_[i] = {point_key_[i], i};
  }
  std::sort(sorted_.begin(), sorted_.end());

  // hash table from cell key to its run in sorted_ (load factor <= 1/2)
  size_t capacity = 16;
  while (capacity < 2 * static_cast<size_t>(n)) capacity *= 2;
  table_.assign(capacity, Slot{});
  const size_t mask = capacity - 1;
  for (int b = 0; b < n;) {
    int e = b + 1;
    while (e < n && sorted_[e].first == sorted_[b].first) ++e;
    size_t slot = Hash(sorted_[b].first) & mask;
    while (table_[slot].begin >= 0) slot = (slot + 1) & mask;
    table_[slot] = Slot{sorted_[b].first, b, e};
    b = e;
  }

  // scan the 3^dim cells around each point; chunks of points may run on several threads,
  // each into its own buffer, concatenated below in index order
  const int zr = dim == 3 ? 1 : 0;
  counts_.resize(n);
  used_chunks_ = 0;
  parallel(n, [&](int begin, int end) {
    Chunk* chunk;
    {
      std::lock_guard<std::mutex> lock(chunk_mutex_);
      if (used_chunks_ == chunks_.size()) chunks_.emplace_back();
      chunk = &chunks_[used_chunks_++];
    }
    chunk->begin = begin;
    chunk->indices.clear();
    std::vector<int>& found = chunk->scratch;
    for (int i = begin; i < end; ++i) {
      found.clear();
      const auto& c = cells_[i];
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -zr; dz <= zr; ++dz) {
            const int slot = Lookup(PackCell(c[0] + dx, c[1] + dy, c[2] + dz));
            if (slot < 0) continue;
            for (int e = table_[slot].begin; e < table_[slot].end; ++e) {
              const int j = sorted_[e].second;
              if (j == i) continue;
              double d2 = 0.0;
              for (int k = 0; k < dim; ++k)
                d2 += (points[j][k] - points[i][k]) * (points[j][k] - points[i][k]);
              if (d2 <= radius2) found.push_back(j);
            }
          }
      std::sort(found.begin(), found.end());
      // a wrapped key can list one cell twice: drop repeats
      found.erase(std::unique(found.begin(), found.end()), found.end());
      chunk->indices.insert(chunk->indices.end(), found.begin(), found.end());
      counts_[i] = static_cast<int>(found.size());
    }
  });

  // offsets from the counts, then the chunks' lists in index order
  for (int i = 0; i < n; ++i) out.offsets[i + 1] = out.offsets[i] + counts_[i];
  out.indices.resize(out.offsets[n]);
  for (size_t k = 0; k < used_chunks_; ++k) {
    const Chunk& chunk = chunks_[k];
    std::copy(chunk.indices.begin(), chunk.indices.end(),
              out.indices.begin() + out.offsets[chunk.begin]);
  }
}

void NeighborGrid::FindBruteForce(std::span<const Vec3> points, double radius2, int dim,
                                  NeighborList& out) {
  // the pairs within the radius with the grid's distance test: d2 summed over k in order of
  // (p_j - p_i)^2, whose value does not depend on the pair's order (negation is exact).
  // Sweep along x: with the points sorted by x, a point is checked against the following ones
  // until (x_t - x_s)^2 > radius^2; every later point has a gap at least as large (rounding is
  // monotone) and d2 >= its dx^2 (the other terms are >= 0), so no pair within the radius is
  // skipped. Points with a NaN x have no neighbours (their d2 is NaN) and are left out.
  const int n = static_cast<int>(points.size());
  if (pairs_.capacity() < static_cast<size_t>(n) * (n - 1) / 2)
    pairs_.reserve(static_cast<size_t>(n) * (n - 1) / 2);  // once: no allocation later
  pairs_.clear();
  counts_.assign(n, 0);

  // the order of the last call, insertion-sorted by (x, index): O(n) when the points moved
  // little; the result is the one sorted order whatever the start
  if (sweep_order_.size() != static_cast<size_t>(n)) {
    sweep_order_.resize(n);
    for (int i = 0; i < n; ++i) sweep_order_[i] = i;
  }
  int* order = sweep_order_.data();
  auto before = [&](int a, int b) {
    const double xa = points[a][0], xb = points[b][0];
    return xa < xb || (xa == xb && a < b);
  };
  int valid = 0;  // points with a NaN x go to the end, in index order
  for (int k = 0; k < n; ++k)
    if (!std::isnan(points[order[k]][0])) order[valid++] = order[k];
  for (int i = 0, k = valid; i < n; ++i)
    if (std::isnan(points[i][0])) order[k++] = i;
  for (int k = 1; k < valid; ++k) {
    const int moving = order[k];
    int m = k;
    for (; m > 0 && before(moving, order[m - 1]); --m) order[m] = order[m - 1];
    order[m] = moving;
  }

  // the coordinates in sweep order, contiguous; d2 from them is the grid's sum bit for bit:
  // (p_j - p_i)_k^2 = (p_b - p_a)_k^2 (negation is exact), and 0.0 + a == a for a >= 0
  sweep_x_.resize(valid);
  sweep_y_.resize(valid);
  sweep_z_.resize(dim == 3 ? valid : 0);
  for (int k = 0; k < valid; ++k) {
    sweep_x_[k] = points[order[k]][0];
    sweep_y_[k] = points[order[k]][1];
    if (dim == 3) sweep_z_[k] = points[order[k]][2];
  }
  const double* xs = sweep_x_.data();
  const double* ys = sweep_y_.data();
  const double* zs = sweep_z_.data();
  for (int s = 0; s < valid; ++s) {
    const double xa = xs[s], ya = ys[s];
    for (int t = s + 1; t < valid; ++t) {
      const double gap = xs[t] - xa;
      const double gap2 = gap * gap;
      if (gap2 > radius2) break;
      double d2 = gap2;
      if (dim >= 2) {  // the grid's test over the first dim components (dim 1: x alone)
        const double dy = ys[t] - ya;
        d2 += dy * dy;
      }
      if (dim == 3) {
        const double dz = zs[t] - zs[s];
        d2 += dz * dz;
      }
      if (d2 <= radius2) {
        const int a = order[s], b = order[t];
        const int i = std::min(a, b), j = std::max(a, b);
        pairs_.emplace_back(i, j);
        ++counts_[i];
        ++counts_[j];
      }
    }
  }
  for (int i = 0; i < n; ++i) out.offsets[i + 1] = out.offsets[i] + counts_[i];
  out.indices.resize(out.offsets[n]);
  std::copy(out.offsets.begin(), out.offsets.end() - 1, counts_.begin());  // next free entry
  for (const auto& [i, j] : pairs_) {
    out.indices[counts_[i]++] = j;
    out.indices[counts_[j]++] = i;
  }
  // each row ascending (the sweep finds the pairs in x order; rows are short)
  for (int i = 0; i < n; ++i) {
    int* row = out.indices.data() + out.offsets[i];
    const int size = out.offsets[i + 1] - out.offsets[i];
    for (int k = 1; k < size; ++k) {
      const int moving = row[k];
      int m = k;
      for (; m > 0 && moving < row[m - 1]; --m) row[m] = row[m - 1];
      row[m] = moving;
    }
  }
}

}  // namespace rt
