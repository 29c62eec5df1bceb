#include "physics/separation_monitor.h"

// FCL is included here, in obstacle_monitor.cpp and in the internal fcl_sphere_object.h only.
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "physics/fcl_sphere_object.h"

namespace rt {
namespace {

using Object = fcl::CollisionObject<double>;

// Each broadphase sphere is inflated by half the margin, times this factor. Two spheres whose
// clearance is below the margin have overlapping inflated spheres, hence overlapping AABBs; the
// factor adds a little slack so that rounding in the AABB bounds can never drop such a pair.
// Extra candidates cost only a clearance evaluation each: the exact filter is clearance < margin.
constexpr double kInflationSlack = 1.0 + 1e-6;

// Leaves FCL's incremental rebalance reinserts per rebalance (FCL's default per update()).
constexpr int kRebalancePasses = 10;

using SphereObject = FclSphereObject;  // physics/fcl_sphere_object.h

// every object of a SeparationMonitor's manager is one of its SphereObjects, which it holds in
// one array: a sphere's index is its place there, found without reading the object (in the
// callback, a cache line less per candidate pair)
int IndexOf(const Object* object, const SphereObject* first) {
  return static_cast<int>(static_cast<const SphereObject*>(object) - first);
}

// Squared distance of the centres of spheres i and j, m^2.
double SquaredDistance(std::span<const Vec3> centres, int i, int j) {
  return (centres[i] - centres[j]).squaredNorm();
}

// Surface clearance of spheres i and j, m, from their centres' squared distance: the closed
// form that Check uses for every candidate (the same bits as |c_i - c_j| - r_i - r_j, whose
// Eigen norm() is the square root of squaredNorm()).
double Clearance(double squared_distance, const std::vector<double>& radii, int i, int j) {
  return std::sqrt(squared_distance) - radii[i] - radii[j];
}

// Running result of one Check, filled by the collide() callback.
struct Accumulator {
  const SphereObject* first = nullptr;  // the monitor's spheres
  std::span<const Vec3> centres;
  const std::vector<double>* radii = nullptr;
  double margin = 0.0;
  SeparationReport report;
};

// collide() callback: one candidate pair (AABBs of inflated spheres overlap). Returns false so
// that the broadphase never stops early. The result is independent of the order of the calls:
// the minimum is taken on (clearance, i, j), and the tree reports each unordered pair once.
bool AccumulatePair(Object* a, Object* b, void* data) {
  auto& acc = *static_cast<Accumulator*>(data);
  int i = IndexOf(a, acc.first);
  int j = IndexOf(b, acc.first);
  if (i > j) std::swap(i, j);
  // a pair farther apart than the margin plus both radii (with a relative slack of 1e-9, far
  // above the few roundings between the squared distance and the clearance) is neither
  // penetrating nor within the margin: skip its square root (on step_benchmark's 10,000-robot
  // grid at its start, 19,800 of the T-space check's 39,402 candidates are such, its
  // diagonal neighbours)
  const double reach = (acc.margin + (*acc.radii)[i] + (*acc.radii)[j]) * (1.0 + 1e-9);
  const double squared = SquaredDistance(acc.centres, i, j);
  if (squared > reach * reach) return false;
  const double c = Clearance(squared, *acc.radii, i, j);
  if (c < 0.0) ++acc.report.penetrating_pairs;
  if (c < acc.margin) {
    SeparationReport& r = acc.report;
    const bool better = !r.exact || c < r.min_clearance ||
                        (c == r.min_clearance && std::pair(i, j) < std::pair(r.pair_i, r.pair_j));
    if (better) {
      r.exact = true;
      r.min_clearance = c;
      r.pair_i = i;
      r.pair_j = j;
    }
  }
  return false;
}

// collide() callback of the cross-check: collects the candidate pairs (i < j).
struct PairCollector {
  const SphereObject* first = nullptr;  // the monitor's spheres
  std::vector<std::pair<int, int>> pairs;
};
bool CollectPair(Object* a, Object* b, void* data) {
  auto& collector = *static_cast<PairCollector*>(data);
  const int i = IndexOf(a, collector.first);
  const int j = IndexOf(b, collector.first);
  collector.pairs.emplace_back(std::min(i, j), std::max(i, j));
  return false;
}

}  // namespace

// Broadphase: fcl::DynamicAABBTreeCollisionManager, refitted each Check (update()). Measured
// with FCL 0.7 on this machine for collide() over 10,000 moving spheres on a grid: dynamic AABB
// tree refitted 4.4 ms (its array variant the same), rebuilt each call 14 ms, SaP 17 ms, SSaP
// 23 ms, interval tree 1.9 s. Objects stay at identity rotation: FCL gives a rotated sphere a
// loose bounding box.
//
// Small N (tests/physics/broadphase_benchmark.cpp, CPU time per Check at load 8 to
// 11; "sparse" is paper2d's world monitor, "dense" has every grid neighbour a candidate):
//   N = 49:    tree 2.8 / 8.8 us (sparse / dense), tree without rebalance 2.6 / 7.7, tree
//              array 3.4 / 9.5, naive 9.5 / 12.4, SaP 2.7 / 4.3, SSaP 6.3 / 15.1;
//   N = 2,025: tree 127 / 665 us, without rebalance 150 / 635, array 145 / 591, naive 17 ms,
//              SaP 0.65 / 0.78 ms, SSaP 1.2 / 2.9 ms.
// SpatialHashing is out: it reports pairs whose boxes do not overlap (54 k candidates for 0
// pairs at N = 2,025), and SaP, the fastest at 49 dense, allocates a list node whenever two
// boxes begin to overlap (a step must not allocate). So the tree at every N, and per N only
// how often it is rebalanced: FCL's update() reinserts 10 leaves (balanceIncremental) on every
// call, 28 % of a Check at N = 49 (callgrind, paper2d 2 s). Instructions of both monitors per
// step (callgrind, paper2d with robots.layout.counts=[n, n]), rebalanced every check against
// every 8th: N = 49, 20 s: 89.4 k against 73.4 k (the traversal, collide(), is the same
// 50.6 k against 50.8 k: the tree does not degrade); 0.5 s runs: N = 100: 74.8 k against
// 62.2 k, N = 144: 96.3 k against 81.0 k, N = 225: 145.4 k against 149.4 k, N = 729: 466 k
// against 571 k; N = 2,025, 0.2 s: 1.70 M against 1.85 M (there the traversal grows by 19 %).
// So up to kRarelyRebalancedMaxSpheres = 192 (between 144 and 225) every 8th check, above it
// every check.
//
// Radius 0 (points, the T-space check): the broadphase spheres always have radius
// r_i + margin/2 > 0, so FCL never sees a degenerate radius-0 sphere in Check, and clearances
// are computed here in closed form, |c_i - c_j| - r_i - r_j, which is exact for points too (and
// signed: FCL's sphere-sphere distance returns -1 for any penetrating pair instead of the depth).
struct SeparationMonitor::Impl {
  std::vector<double> radii;
  double margin = 0.0;
  // the inflated spheres, sphere i at objects[i]: filled in the constructor after one reserve()
  // and never resized, so the addresses the tree holds stay valid
  std::vector<SphereObject> objects;
  int rebalance_every = 1;  // checks per incremental rebalance of the tree
  long checks = 0;
  fcl::DynamicAABBTreeCollisionManager<double> manager;
  bool registered = false;

  void Update(std::span<const Vec3> centres) {
    if (centres.size() != radii.size()) {
      // a programming error aborts loudly
      std::fprintf(stderr, "regiontrack: SeparationMonitor: centres must have size() entries\n");
      std::abort();
    }
    for (size_t i = 0; i < centres.size(); ++i) {
      if (!centres[i].allFinite()) {
        throw std::domain_error("SeparationMonitor::Check: centre of sphere " + std::to_string(i) +
                                " is not finite");
      }
      objects[i].MoveTo(centres[i]);
    }
    if (!registered) {
      // first call: one bulk build of the tree, in index order
      std::vector<Object*> raw;
      raw.reserve(objects.size());
      for (auto& o : objects) raw.push_back(&o);
      manager.registerObjects(raw);
      manager.setup();
      registered = true;
    } else {
      // refit all leaves, then (every rebalance_every-th check) FCL's incremental rebalance;
      // balanceIncremental(0) does nothing
      manager.tree_incremental_balance_pass =
          ++checks % rebalance_every == 0 ? kRebalancePasses : 0;
      manager.update();
    }
  }
};

SeparationMonitor::SeparationMonitor(std::span<const double> radii, double margin,
                                     int rebalance_every)
    : impl_(std::make_unique<Impl>()) {
  if (!(margin > 0.0) || !std::isfinite(margin)) {
    throw std::invalid_argument("SeparationMonitor: margin must be positive and finite");
  }
  if (rebalance_every < 0)
    throw std::invalid_argument("SeparationMonitor: rebalance_every must be >= 0");
  for (size_t i = 0; i < radii.size(); ++i) {
    if (!(radii[i] >= 0.0) || !std::isfinite(radii[i])) {
      throw std::invalid_argument("SeparationMonitor: radius must be >= 0 and finite (sphere " +
                                  std::to_string(i) + ")");
    }
  }
  Impl& m = *impl_;
  m.radii.assign(radii.begin(), radii.end());
  m.margin = margin;
  m.rebalance_every =
      rebalance_every > 0 ? rebalance_every : RebalanceEveryForSize(static_cast<int>(radii.size()));
  m.objects.reserve(radii.size());
  const double inflation = 0.5 * margin * kInflationSlack;
  // spheres of the same inflated radius share one FCL geometry: at 10,000 robots of one radius
  // that is 10,000 fewer heap objects of 128 bytes (plus their shared_ptr blocks) among the
  // monitor's working set, and MoveTo reads one local box instead of each sphere's own
  std::map<double, std::shared_ptr<fcl::Sphere<double>>> spheres;  // by radius (finite, > 0)
  const auto sphere_of_radius = [&spheres](double radius) {
    auto& sphere = spheres[radius];
    if (!sphere) sphere = std::make_shared<fcl::Sphere<double>>(radius);
    return sphere;
  };
  for (size_t i = 0; i < radii.size(); ++i)
    m.objects.emplace_back(sphere_of_radius(radii[i] + inflation));
}

SeparationMonitor::~SeparationMonitor() = default;
SeparationMonitor::SeparationMonitor(SeparationMonitor&&) noexcept = default;
SeparationMonitor& SeparationMonitor::operator=(SeparationMonitor&&) noexcept = default;

SeparationReport SeparationMonitor::Check(std::span<const Vec3> centres) {
  Impl& m = *impl_;
  m.Update(centres);

  // candidates from the broadphase, each measured exactly as it is reported
  Accumulator acc;
  acc.first = m.objects.data();
  acc.centres = centres;
  acc.radii = &m.radii;
  acc.margin = m.margin;
  if (!m.objects.empty()) m.manager.collide(&acc, AccumulatePair);

  // no pair within the margin: the clearance is at least the margin
  if (!acc.report.exact) acc.report.min_clearance = m.margin;
  return acc.report;
}

FclCrossCheck SeparationMonitor::CrossCheckWithFclDistance(std::span<const Vec3> centres) {
  Impl& m = *impl_;
  m.Update(centres);
  PairCollector collector;
  collector.first = m.objects.data();
  if (!m.objects.empty()) m.manager.collide(&collector, CollectPair);

  // exact FCL distances between the un-inflated spheres of the separated candidates
  FclCrossCheck check;
  fcl::DistanceRequest<double> request;
  for (const auto& [i, j] : collector.pairs) {
    const double c = Clearance(SquaredDistance(centres, i, j), m.radii, i, j);
    if (!(c > 0.0 && c < m.margin)) continue;
    Object a(std::make_shared<fcl::Sphere<double>>(m.radii[i]),
             fcl::Transform3<double>(Eigen::Translation3d(centres[i])));
    Object b(std::make_shared<fcl::Sphere<double>>(m.radii[j]),
             fcl::Transform3<double>(Eigen::Translation3d(centres[j])));
    fcl::DistanceResult<double> result;
    const double d = fcl::distance(&a, &b, request, result);
    ++check.pairs;
    check.max_difference = std::max(check.max_difference, std::abs(d - c));
  }
  return check;
}

int SeparationMonitor::RebalanceEveryForSize(int n) {
  return n <= kRarelyRebalancedMaxSpheres ? kRarelyRebalancedEvery : 1;
}

int SeparationMonitor::size() const { return static_cast<int>(impl_->radii.size()); }

double SeparationMonitor::margin() const { return impl_->margin; }

}  // namespace rt
