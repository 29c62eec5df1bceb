#pragma once
/// Fixed-radius neighbour search N_i = { j != i : |p_j - p_i| <= radius } in O(N).
///
/// A uniform grid with cell size `radius`, hashed (open addressing) so that its memory is
/// O(N) however far apart the points are, rebuilt each step into storage that is reused.
/// Why not nanoflann (the Debian library the brief names for this): core/ links Eigen only,
/// and for a fixed radius with points at least r apart a grid visits O(1) candidates per
/// point, with no O(N log N) tree build.
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <span>
#include <utility>
#include <vector>

#include "core/parallel.h"
#include "core/types.h"

namespace rt {

/// Neighbour lists in compressed-row form; each row is sorted by ascending index.
struct NeighborList {
  std::vector<int> offsets;  ///< size N + 1
  std::vector<int> indices;  ///< neighbours of i are indices[offsets[i] .. offsets[i+1])
  std::span<const int> Of(int i) const {
    return {indices.data() + offsets[i], static_cast<size_t>(offsets[i + 1] - offsets[i])};
  }
  int size() const { return offsets.empty() ? 0 : static_cast<int>(offsets.size()) - 1; }
};

class NeighborGrid {
 public:
  NeighborGrid() = default;
  // the grid is scratch storage: a copy starts empty (and gets its own mutex)
  NeighborGrid(const NeighborGrid& other) : NeighborGrid() {
    brute_force_max_points_ = other.brute_force_max_points_;
  }
  NeighborGrid& operator=(const NeighborGrid& other) {
    brute_force_max_points_ = other.brute_force_max_points_;
    return *this;
  }

  /// Fills `out` for `points` (only the first `dim` components are used). radius > 0.
  /// `parallel` may scan chunks of points on several threads; the lists are the same.
  /// Up to brute_force_max_points() points the pairs are checked directly instead (serially): a
  /// sweep along x (the points sorted by x, each checked against the next ones until their x
  /// gap alone exceeds the radius), the same distance test on the same arithmetic, so the same
  /// lists, without the grid's set-up.
  void Find(std::span<const Vec3> points, double radius, int dim, NeighborList& out,
            const ParallelFor& parallel = SerialFor);

  /// Sets below which size Find checks every pair instead of building the grid (0: always the
  /// grid). The default kBruteForceMaxPoints is where the two cost the same (README
  /// "Performance").
  void set_brute_force_max_points(int n) { brute_force_max_points_ = n; }
  int brute_force_max_points() const { return brute_force_max_points_; }
  static constexpr int kBruteForceMaxPoints = 192;

 private:
  void FindBruteForce(std::span<const Vec3> points, double radius2, int dim, NeighborList& out);
  int brute_force_max_points_ = kBruteForceMaxPoints;
  std::vector<std::pair<int, int>> pairs_;  // brute force: the pairs i < j within the radius
  std::vector<int> sweep_order_;  // brute force: the points by x (kept: nearly sorted next call)
  std::vector<double> sweep_x_, sweep_y_, sweep_z_;  // their coordinates in that order
  struct Slot {
    uint64_t key = 0;
    int begin = -1;  ///< first entry of the cell in sorted_, -1 when empty
    int end = -1;
  };
  int Lookup(uint64_t key) const;
  std::vector<uint64_t> point_key_;
  std::vector<std::array<int64_t, 3>> cells_;
  std::vector<std::pair<uint64_t, int>> sorted_;  // (cell key, point index)
  std::vector<Slot> table_;
  struct Chunk {
    int begin = 0;
    std::vector<int> indices, scratch;
  };
  std::vector<int> counts_;
  std::deque<Chunk> chunks_;  // reused across calls; a deque keeps chunks in place as it grows
  size_t used_chunks_ = 0;
  std::mutex chunk_mutex_;
};

}  // namespace rt
