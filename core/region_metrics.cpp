#include "core/region_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rt {

double RegionWorldDistance(const Region& region, const RegionFrame& frame, const Vec3& x) {
  const Vec3 T = frame.A * (x - frame.origin);
  double distance = 0.0;
  RowEval f;
  for (const RegionRow& row : region.rows)
    if (EvaluateRowIfViolated(row, T, region.dim, f))
      distance = std::max(distance, RowWorldDistance(frame.A, f));
  return distance;
}

std::vector<Vec3> RowOutline2d(const RegionRow& row, const RegionFrame& frame, int samples,
                               double half_length) {
  std::vector<Vec3> points;
  auto to_world = [&](const Vec3& T) { return Vec3(frame.A_bar * T + frame.origin); };
  if (row.shape == RowShape::kHalfSpace) {
    // n . (T - c) = d: the point c + d n and the direction perpendicular to n (in T space)
    const Vec3 n(row.normal.x(), row.normal.y(), 0.0);
    const Vec3 base = row.centre + row.offset * n;
    const Vec3 along(-n.y(), n.x(), 0.0);
    for (int k = 0; k < samples; ++k) {
      const double s = -half_length + 2.0 * half_length * k / std::max(samples - 1, 1);
      points.push_back(to_world(base + s * along));
    }
    return points;
  }
  // superellipse |y1/a1|^p + |y2/a2|^p = 1: y_k = a_k sign(c) |c|^(2/p) with c = cos, sin
  const double e = 2.0 / row.exponent;
  for (int k = 0; k < samples; ++k) {
    const double angle = 2.0 * 3.14159265358979323846 * k / std::max(samples - 1, 1);
    const double c = std::cos(angle), s = std::sin(angle);
    const Vec3 y(row.semi_axes.x() * std::copysign(std::pow(std::abs(c), e), c),
                 row.semi_axes.y() * std::copysign(std::pow(std::abs(s), e), s), 0.0);
    points.push_back(to_world(row.centre + y));
  }
  return points;
}

}  // namespace rt
