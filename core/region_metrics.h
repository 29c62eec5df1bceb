#pragma once
/// World-space measures of how far robots are from the desired region, for reporting.
#include <limits>
#include <vector>

#include "core/region.h"
#include "core/region_motion.h"
#include "core/types.h"

namespace rt {

/// First-order world distance from x to the region at the frame's instant:
///   max over violated rows of f_l / |grad_x f_l|,  grad_x f_l = A^T grad_T f_l,
/// and 0 when every row holds. Exact for circles, spheres and half-spaces under rotation and
/// uniform scale; a close estimate near the boundary otherwise. Metres.
double RegionWorldDistance(const Region& region, const RegionFrame& frame, const Vec3& x);

/// One violated row's term of RegionWorldDistance: f / |A^T grad_T f| (+inf when the gradient
/// vanishes), for A = Abar^-1. Metres.
inline double RowWorldDistance(const Mat3& A, const RowEval& f) {
  const double slope = (A.transpose() * f.gradient).norm();
  return slope > 0.0 ? f.value / slope : std::numeric_limits<double>::infinity();
}

/// The world curve f_l = 0 of one 2D superellipse row at the frame's instant, as `samples`
/// points (closed: the last equals the first). A half-space row gives its boundary line
/// clipped to `half_length` m either side of the point nearest the centre. For plots.
std::vector<Vec3> RowOutline2d(const RegionRow& row, const RegionFrame& frame, int samples,
                               double half_length = 10.0);

}  // namespace rt
