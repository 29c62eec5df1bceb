#pragma once
/// Shared vector types of core/.
///
/// Design decision: every state vector is an Eigen::Vector3d, in 2D as in 3D. A 2D scene keeps
/// every z component at exactly zero (Bullet locks the plane and every core function returns
/// zero z rows and columns when `dim == 2`), so one code path serves both dimensions, matching
/// Bullet's btVector3 and FCL's Vector3. Fixed-size types: no heap allocation inside a step.
#include <Eigen/Core>

namespace rt {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Zeroes the z row and column of a matrix (2D scenes), leaves it unchanged in 3D.
inline void ProjectToDim(int dim, Mat3& m) {
  if (dim == 2) {
    m.row(2).setZero();
    m.col(2).setZero();
  }
}
inline void ProjectToDim(int dim, Vec3& v) {
  if (dim == 2) v.z() = 0.0;
}

}  // namespace rt
