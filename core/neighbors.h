#pragma once
/// Fixed-radius neighbour search N_i = { j != i : |p_j - p_i| <= radius } in O(N).
///
/// A uniform grid with cell size `radius`, hashed (open addressing) so that its memory is
/// O(N) however far apart the points are, rebuilt into storage that is reused.
///
/// Lists kept across calls (a Verlet skin): a build finds the candidates within
/// radius + skin and keeps them with the points' positions; while every point has moved less
/// than about half the skin since then, a later call with the same size, dimension and radius
/// only filters the candidates by the exact distance test (no grid, no sort), else it builds
/// again. The lists are the same either way, entry for entry.
///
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
    skin_fraction_ = other.skin_fraction_;
  }
  NeighborGrid& operator=(const NeighborGrid& other) {
    brute_force_max_points_ = other.brute_force_max_points_;
    skin_fraction_ = other.skin_fraction_;
    kept_valid_ = false;
    return *this;
  }

  /// Fills `out` for `points` (only the first `dim` components are used). radius > 0.
  /// `parallel` may scan chunks of points on several threads; the lists are the same.
  /// Up to brute_force_max_points() points the pairs are checked directly instead (serially): a
  /// sweep along x (the points sorted by x, each checked against the next ones until their x
  /// gap alone exceeds the radius), the same distance test on the same arithmetic, so the same
  /// lists, without the grid's set-up.
  /// Several calls in a row may reuse the candidates of an earlier call (see above); the result
  /// depends only on this call's arguments.
  void Find(std::span<const Vec3> points, double radius, int dim, NeighborList& out,
            const ParallelFor& parallel = SerialFor);

  /// Sets below which size Find checks every pair instead of building the grid (0: always the
  /// grid). The default kBruteForceMaxPoints is where the two cost the same (README
  /// "Performance").
  void set_brute_force_max_points(int n) {
    brute_force_max_points_ = n;
    kept_valid_ = false;
  }
  int brute_force_max_points() const { return brute_force_max_points_; }
  static constexpr int kBruteForceMaxPoints = 192;

  /// The skin as a fraction of the radius (kSkinFraction by default; below 1e-6: no lists are
  /// kept, every call searches afresh, as before the skin), on both paths, in 2D and 3D.
  void set_skin_fraction(double fraction) {
    skin_fraction_ = fraction;
    kept_valid_ = false;
  }
  double skin_fraction() const { return skin_fraction_; }
  /// Measured (callgrind): a larger skin builds less often but
  /// filters more candidates. On the 10,000-robot benchmark grid (spacing 0.45, R 0.5) a call
  /// cost 4.01 M instructions at 0.05, 3.11 M at 0.1, 2.72 M at 0.2 and 2.89 M at 0.3 (the
  /// diagonal neighbours at 0.636 become candidates), against 17.7 M without the skin; on
  /// paper2d 0.1 and 0.2 were within 5%.
  static constexpr double kSkinFraction = 0.2;
  /// Calls that searched (built candidates) and calls that only filtered kept candidates.
  long builds() const { return builds_; }
  long reuses() const { return reuses_; }

 private:
  /// The search of every pair within `radius` (without a skin): the sweep or the grid.
  void Search(std::span<const Vec3> points, double radius, int dim, NeighborList& out,
              const ParallelFor& parallel);
  void FindGrid(std::span<const Vec3> points, double radius, int dim, NeighborList& out,
                const ParallelFor& parallel);
  void FindBruteForce(std::span<const Vec3> points, double radius2, int dim, NeighborList& out);
  /// Filters candidates_ by the exact test into `out`; with `check`, first of all gives up
  /// (returns false, `out` unspecified) if a point moved beyond the bound since the build.
  bool Filter(std::span<const Vec3> points, double radius2, int dim, bool check, NeighborList& out,
              const ParallelFor& parallel);

  double skin_fraction_ = kSkinFraction;
  bool kept_valid_ = false;  // candidates_ and kept_points_ describe the last build
  int kept_dim_ = 0;
  double kept_radius_ = 0.0;
  double kept_bound2_ = 0.0;       // squared displacement below which candidates_ hold
  std::vector<Vec3> kept_points_;  // the points at the build
  NeighborList candidates_;        // the lists within radius + skin at the build
  std::vector<int> staged_;        // the filtered rows at the candidates' offsets
  long builds_ = 0, reuses_ = 0;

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
