#pragma once
/// Independent check of the robots' separation, with FCL, knowing nothing of the controller or of
/// Bullet: the smallest surface clearance |c_i - c_j| - r_i - r_j over all pairs i < j, and how
/// many pairs interpenetrate (clearance < 0).
///
/// Only pairs closer than `margin` are measured exactly. A broadphase collide() over spheres
/// inflated by margin/2 each yields every pair whose clearance may be below the margin (no
/// O(N^2) loop); each candidate's clearance is then computed exactly. When no pair is within the
/// margin the report says so (exact = false) and min_clearance equals the margin, meaning "at
/// least margin". This is much faster than the broadphase's self-distance query, which is
/// superlinear in N (3.7 s at 10,000 spheres, against about 6 ms for this method; see
/// tests/physics/physics_benchmark.cpp).
///
/// The same class checks the paper's requirement |T_i - T_j| >= r in T-space: pass radii 0 and
/// the T positions, and compare min_clearance with r (take margin > r).
///
/// This header exposes plain Eigen types only; physics/separation_monitor.cpp is the one file
/// that includes FCL.
#include <memory>
#include <span>

#include "core/types.h"

namespace rt {

/// Result of one separation check.
struct SeparationReport {
  /// Smallest clearance over all pairs, m. Exact when `exact`; otherwise equal to the margin,
  /// meaning "at least margin".
  double min_clearance = 0.0;
  /// True when some pair has clearance < margin (then min_clearance and the pair are exact).
  bool exact = false;
  int pair_i = -1;            ///< the closest pair, pair_i < pair_j (ties: smallest (i, j));
  int pair_j = -1;            ///< -1 both when !exact
  int penetrating_pairs = 0;  ///< number of pairs with clearance < 0
};

/// Result of SeparationMonitor::CrossCheckWithFclDistance.
struct FclCrossCheck {
  int pairs = 0;                ///< separated candidate pairs measured with fcl::distance
  double max_difference = 0.0;  ///< largest |fcl::distance - closed form|, m
};

/// Separation check of N spheres with fixed radii.
class SeparationMonitor {
 public:
  /// radii (m, >= 0; 0 for points) fix N; margin > 0 (m) is the clearance below which pairs are
  /// measured exactly. Throws std::invalid_argument on a negative or non-finite radius or margin,
  /// or a negative rebalance_every.
  /// The broadphase tree is refitted on every Check and gets FCL's incremental rebalance on
  /// every rebalance_every-th one (0: RebalanceEveryForSize(N), the measured choice). Reports
  /// never depend on it, only the time does.
  SeparationMonitor(std::span<const double> radii, double margin, int rebalance_every = 0);
  /// Checks per rebalance chosen for N spheres (physics/separation_monitor.cpp has the
  /// measurement).
  static int RebalanceEveryForSize(int n);
  /// Up to this many spheres the tree is rebalanced every kRarelyRebalancedEvery-th check,
  /// above it on every check.
  static constexpr int kRarelyRebalancedMaxSpheres = 192;
  static constexpr int kRarelyRebalancedEvery = 8;
  ~SeparationMonitor();
  SeparationMonitor(const SeparationMonitor&) = delete;
  SeparationMonitor& operator=(const SeparationMonitor&) = delete;
  SeparationMonitor(SeparationMonitor&&) noexcept;
  SeparationMonitor& operator=(SeparationMonitor&&) noexcept;

  /// Checks the spheres at these centres (m, N entries). Deterministic: the result does not
  /// depend on the order in which the broadphase reports pairs. Throws std::domain_error if a
  /// centre is not finite (numerical trouble upstream; the caller records a stop reason).
  SeparationReport Check(std::span<const Vec3> centres);

  /// Cross-check for tests: finds the candidate pairs as Check does, measures every separated
  /// one (clearance in (0, margin)) with fcl::distance on un-inflated spheres, and compares with
  /// the closed-form clearance that Check uses.
  FclCrossCheck CrossCheckWithFclDistance(std::span<const Vec3> centres);

  /// Number of spheres N.
  int size() const;
  /// The margin, m.
  double margin() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rt
