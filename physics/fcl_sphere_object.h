#pragma once
/// Internal to physics/ (and its broadphase benchmark): an FCL sphere whose bounding box is set
/// directly. Includes FCL; nothing outside physics/ and tests/physics/ may include it.
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision_object.h>

#include <memory>

#include "core/types.h"

namespace rt {

/// A broadphase sphere at identity rotation. MoveTo sets what setTranslation + computeAABB set
/// (the translation, and the local box [-r, r]^3 translated, the same additions FCL makes),
/// without computeAABB's fuzzy isIdentity() test of the rotation, which is most of its cost
/// (measured: tests/physics/broadphase_benchmark.cpp, BM_MoveObjects*).
class FclSphereObject final : public fcl::CollisionObject<double> {
 public:
  explicit FclSphereObject(double radius)
      : FclSphereObject(std::make_shared<fcl::Sphere<double>>(radius)) {}
  /// A sphere sharing its geometry with others of the same radius. SeparationMonitor's
  /// manager (registerObjects, setup, update, self-collide) reads only each object's box and
  /// address, and MoveTo the shared local box; nothing may change the shared geometry
  /// (setCostDensity, say), which would change it for every sphere of that radius.
  explicit FclSphereObject(const std::shared_ptr<fcl::Sphere<double>>& sphere)
      : fcl::CollisionObject<double>(sphere, fcl::Transform3<double>::Identity()) {}
  void MoveTo(const Vec3& centre) {
    t.translation() = centre;
    aabb.min_ = cgeom->aabb_local.min_ + centre;
    aabb.max_ = cgeom->aabb_local.max_ + centre;
  }
};

}  // namespace rt
