#pragma once
/// Independent check of the robots' clearance from the obstacles, with FCL's own narrowphase on
/// the real shapes, knowing nothing of the controller's analytic distance (docs/obstacles.md).
///
/// Each obstacle becomes an FCL object built from its shape parameters: a sphere is an
/// fcl::Sphere, a box an fcl::Box, a capsule an fcl::Capsule, a 2D polygon a triangulated prism
/// and a mesh FCL's triangles (fcl::TriangleP) in an AABB tree, measured by FCL's closed-form
/// point-to-triangle distance and signed by core's pseudo-normal test. In 2D the robots lie in the
/// plane z = 0 and the 2D shapes are extruded along z (a box of height 2 m, a prism of height 2 m;
/// a circle stays a sphere): the distance of a sphere centred in the plane to such a body is the
/// in-plane distance. Moving obstacles are placed at each check's time by the same rigid motion as
/// in the model, x = Rot(t) p + o(t).
///
/// Candidate pairs come from a broadphase: FCL's DynamicAABBTreeCollisionManager over the
/// robots' spheres inflated by the margin, collided with a second tree over the obstacles; never
/// all robot-obstacle pairs. Each candidate's clearance, |x - shape| - robot radius (negative
/// when they interpenetrate), is then measured with fcl::distance (signed). Pairs whose
/// clearance is at least the margin are not reported; when none is below the margin the report
/// says so (exact = false) and min_clearance equals the margin, meaning "at least margin".
///
/// This header exposes plain Eigen types only; physics/obstacle_monitor.cpp is the one file of
/// the obstacle check that includes FCL.
#include <memory>
#include <span>
#include <vector>

#include "core/obstacle.h"
#include "core/triangle_mesh.h"
#include "core/types.h"

namespace rt {

/// Result of one obstacle check.
struct ObstacleClearanceReport {
  /// Smallest robot-obstacle clearance, m (surface to surface, negative when they
  /// interpenetrate). Exact when `exact`; otherwise equal to the margin ("at least margin").
  double min_clearance = 0.0;
  bool exact = false;       ///< some pair has clearance < margin
  int robot = -1;           ///< the closest pair (ties: smallest (robot, obstacle)); -1 when !exact
  int obstacle = -1;        ///< index into the obstacle list; -1 when !exact
  int contact_pairs = 0;    ///< pairs with clearance <= 0 (physical contact)
  int candidate_pairs = 0;  ///< pairs the broadphase reported (measured with fcl::distance)
};

/// FCL check of N spheres (robots) against a fixed list of obstacles.
class ObstacleMonitor {
 public:
  /// Obstacles as in the model (ValidateObstacle holds; a mesh's query must have Triangles(),
  /// which FCL is given); robot radii
  /// (m, > 0) fix N; margin > 0 (m) is the clearance below which pairs are measured. Throws
  /// std::invalid_argument on a bad radius, margin or obstacle.
  ObstacleMonitor(std::span<const Obstacle> obstacles, std::span<const double> robot_radii,
                  double margin);
  ~ObstacleMonitor();
  ObstacleMonitor(const ObstacleMonitor&) = delete;
  ObstacleMonitor& operator=(const ObstacleMonitor&) = delete;
  ObstacleMonitor(ObstacleMonitor&&) noexcept;
  ObstacleMonitor& operator=(ObstacleMonitor&&) noexcept;

  /// Checks the robots at these centres (m, N entries) against the obstacles placed at time t
  /// (s). Deterministic: independent of the order in which the broadphase reports pairs. Throws
  /// std::domain_error if a centre is not finite.
  ObstacleClearanceReport Check(std::span<const Vec3> centres, double t);

  /// FCL's signed clearance of one sphere (centre m, radius m, > 0) from obstacle k at time t,
  /// without the broadphase (for tests and cross-checks).
  double Clearance(int obstacle, const Vec3& centre, double radius, double t) const;

  int robots() const;     ///< N
  int obstacles() const;  ///< number of obstacles
  double margin() const;  ///< m

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// core's NearestTriangleSearch (core/triangle_mesh.h) on FCL: the triangles as fcl::TriangleP
/// objects in a DynamicAABBTreeCollisionManager (a bounding-volume hierarchy), the nearest one
/// from its distance() traversal with FCL's closed-form sphere-triangle distance at the leaves,
/// O(log faces) per query instead of core's O(faces). (FCL's BVHModel-to-shape distance would
/// allocate on every query.) Thread-safe for concurrent queries; no query allocates, a thread's
/// first included (the probe shape is the call's own, on its stack).
class FclNearestTriangle : public NearestTriangleSearch {
 public:
  explicit FclNearestTriangle(const TriangleMesh& mesh);
  ~FclNearestTriangle() override;
  int NearestFace(const Vec3& y) const override;
  /// FCL's own unsigned distance from y to the mesh surface (m), and the triangle it found.
  double SurfaceDistance(const Vec3& y, int& face) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The mesh distance the controller uses: core's TriangleMeshDistance with the nearest triangle
/// found by FCL (sign from pseudo-normals). Throws std::invalid_argument for an open mesh.
std::shared_ptr<const TriangleMeshDistance> MakeFclMeshDistance(TriangleMesh mesh);

/// Replaces the query of every mesh obstacle by MakeFclMeshDistance of its triangles: what
/// app/sim injects before the controller sees a scene. Other shapes are left alone.
void InjectFclMeshDistance(std::vector<Obstacle>& obstacles);

}  // namespace rt
