#include "core/obstacle.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace rt {
namespace {

Mat3 Skew(const Vec3& k) {
  Mat3 s;
  s << 0.0, -k.z(), k.y(), k.z(), 0.0, -k.x(), -k.y(), k.x(), 0.0;
  return s;
}

/// Distance to a point at u = y - p: |u|, u/|u|, (I - g g^T)/|u|.
DistanceSample PointDistance(const Vec3& u, int dim) {
  DistanceSample s;
  const double n = u.norm();
  s.distance = n;
  s.gradient = u / n;
  s.hessian = (Mat3::Identity() - s.gradient * s.gradient.transpose()) / n;
  ProjectToDim(dim, s.hessian);
  return s;
}

/// Unsigned distance from y to the segment [a, b] (a != b).
DistanceSample SegmentDistance(const Vec3& y, const Vec3& a, const Vec3& b, int dim) {
  const Vec3 e = b - a;
  const double along = (y - a).dot(e) / e.squaredNorm();
  if (along <= 0.0) return PointDistance(y - a, dim);
  if (along >= 1.0) return PointDistance(y - b, dim);
  // interior: distance to the line, Hessian (I - e e^T - g g^T) / d
  const Vec3 e_unit = e.normalized();
  const Vec3 u = (y - a) - (y - a).dot(e_unit) * e_unit;
  DistanceSample s;
  const double n = u.norm();
  s.distance = n;
  s.gradient = u / n;
  s.hessian =
      (Mat3::Identity() - e_unit * e_unit.transpose() - s.gradient * s.gradient.transpose()) / n;
  ProjectToDim(dim, s.hessian);
  return s;
}

DistanceSample BoxDistance(const Obstacle& o, const Vec3& y) {
  const int dim = o.dim;
  const Vec3 q = o.orientation.transpose() * (y - o.center);
  Vec3 excess = Vec3::Zero(), sign = Vec3::Ones();
  bool outside = false;
  for (int k = 0; k < dim; ++k) {
    excess[k] = std::abs(q[k]) - o.half_extents[k];
    sign[k] = q[k] >= 0.0 ? 1.0 : -1.0;
    outside = outside || excess[k] > 0.0;
  }
  DistanceSample s;
  Vec3 g_local = Vec3::Zero();
  Mat3 h_local = Mat3::Zero();
  if (outside) {
    // nearest feature spanned by the axes with positive excess (face, edge or vertex)
    Vec3 w = Vec3::Zero();
    Mat3 p = Mat3::Zero();
    for (int k = 0; k < dim; ++k)
      if (excess[k] > 0.0) {
        w[k] = sign[k] * excess[k];
        p(k, k) = 1.0;
      }
    s.distance = w.norm();
    g_local = w / s.distance;
    h_local = (p - g_local * g_local.transpose()) / s.distance;
  } else {
    // inside: the nearest face; the distance is affine there (zero Hessian)
    int nearest = 0;
    for (int k = 1; k < dim; ++k)
      if (excess[k] > excess[nearest]) nearest = k;
    s.distance = excess[nearest];
    g_local[nearest] = sign[nearest];
  }
  s.gradient = o.orientation * g_local;
  s.hessian = o.orientation * h_local * o.orientation.transpose();
  ProjectToDim(dim, s.gradient);
  ProjectToDim(dim, s.hessian);
  return s;
}

DistanceSample PolygonDistance(const Obstacle& o, const Vec3& y) {
  const size_t n = o.vertices.size();
  auto vertex = [&](size_t k) {
    const Vec2& v = o.vertices[k % n];
    return Vec3(v.x(), v.y(), 0.0);
  };
  // signed distances to the edge lines (outward normals of a counter-clockwise polygon)
  double max_line = -std::numeric_limits<double>::infinity();
  Vec3 max_normal = Vec3::Zero();
  for (size_t k = 0; k < n; ++k) {
    const Vec3 e = vertex(k + 1) - vertex(k);
    const Vec3 normal = Vec3(e.y(), -e.x(), 0.0).normalized();
    const double line = normal.dot(y - vertex(k));
    if (line > max_line) {
      max_line = line;
      max_normal = normal;
    }
  }
  if (max_line <= 0.0) {
    DistanceSample s;
    s.distance = max_line;
    s.gradient = max_normal;
    return s;
  }
  // outside a convex polygon: the nearest edge segment
  DistanceSample best;
  best.distance = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < n; ++k) {
    const DistanceSample s = SegmentDistance(y, vertex(k), vertex(k + 1), 2);
    if (s.distance < best.distance) best = s;
  }
  return best;
}

/// C2 positive part of width w (docs/obstacles.md section 2a): s(e) = 0 for e <= 0,
/// w (u^3 - u^4/2) with u = e/w on (0, w), e - w/2 beyond; s' = 3u^2 - 2u^3 (smoothstep),
/// s'' = 6u(1 - u)/w. 0 <= s(e) <= max(e, 0) and max(e, 0) - s(e) <= w/2.
struct SmoothPart {
  double value = 0.0, slope = 0.0, curvature = 0.0;
};
SmoothPart SmoothPositivePart(double e, double w) {
  SmoothPart p;
  if (e <= 0.0) return p;
  if (e >= w) {
    p.value = e - 0.5 * w;
    p.slope = 1.0;
    return p;
  }
  const double u = e / w;
  p.value = w * u * u * u * (1.0 - 0.5 * u);
  p.slope = u * u * (3.0 - 2.0 * u);
  p.curvature = 6.0 * u * (1.0 - u) / w;
  return p;
}

/// Smooth box distance outside: |w_s| with w_s,k = sign(q_k) s(e_k); exact inside.
DistanceSample SmoothBoxDistance(const Obstacle& o, const Vec3& y, double width) {
  const int dim = o.dim;
  const Vec3 q = o.orientation.transpose() * (y - o.center);
  Vec3 value = Vec3::Zero(), slope = Vec3::Zero(), curvature = Vec3::Zero();
  bool outside = false;
  for (int k = 0; k < dim; ++k) {
    const double excess = std::abs(q[k]) - o.half_extents[k];
    outside = outside || excess > 0.0;
    const SmoothPart p = SmoothPositivePart(excess, width);
    const double sign = q[k] >= 0.0 ? 1.0 : -1.0;
    value[k] = p.value;
    slope[k] = sign * p.slope;  // d s(e_k) / d q_k
    curvature[k] = p.slope * p.slope + p.value * p.curvature;
  }
  if (!outside) return BoxDistance(o, y);
  DistanceSample s;
  s.distance = value.norm();
  // d = |s|, grad_q d = s s' sign / d, Hess_q d = (diag(s'^2 + s s'') - g g^T) / d
  const Vec3 g_local = value.cwiseProduct(slope) / s.distance;
  const Mat3 h_local = (Mat3(curvature.asDiagonal()) - g_local * g_local.transpose()) / s.distance;
  s.gradient = o.orientation * g_local;
  s.hessian = o.orientation * h_local * o.orientation.transpose();
  ProjectToDim(dim, s.gradient);
  ProjectToDim(dim, s.hessian);
  return s;
}

/// Smooth distance to the segment [a, b]: sqrt(|u_perp|^2 + s(e)^2) with the excess along the
/// segment e = |t - L/2| - L/2 (t the coordinate along it from a).
DistanceSample SmoothSegmentDistance(const Vec3& y, const Vec3& a, const Vec3& b, int dim,
                                     double width) {
  const Vec3 axis = b - a;
  const double length = axis.norm();
  const Vec3 e_unit = axis / length;
  const double t = (y - a).dot(e_unit);
  const Vec3 u = (y - a) - t * e_unit;
  const double sign = t >= 0.5 * length ? 1.0 : -1.0;
  const SmoothPart p = SmoothPositivePart(std::abs(t - 0.5 * length) - 0.5 * length, width);
  DistanceSample s;
  s.distance = std::sqrt(u.squaredNorm() + p.value * p.value);
  s.gradient = (u + (p.value * p.slope * sign) * e_unit) / s.distance;
  s.hessian = (Mat3::Identity() - e_unit * e_unit.transpose() +
               (p.slope * p.slope + p.value * p.curvature) * e_unit * e_unit.transpose() -
               s.gradient * s.gradient.transpose()) /
              s.distance;
  ProjectToDim(dim, s.gradient);
  ProjectToDim(dim, s.hessian);
  return s;
}

/// Soft minimum -mu log sum_k exp(-d_k / mu) of the polygon's smooth edge-segment distances
/// outside (mu = width / 4); exact inside.
DistanceSample SmoothPolygonDistance(const Obstacle& o, const Vec3& y, double width) {
  const DistanceSample exact = PolygonDistance(o, y);
  if (exact.distance <= 0.0) return exact;
  const size_t n = o.vertices.size();
  auto vertex = [&](size_t k) {
    const Vec2& v = o.vertices[k % n];
    return Vec3(v.x(), v.y(), 0.0);
  };
  const double mu = 0.25 * width;
  std::vector<DistanceSample> edges(n);
  double nearest = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < n; ++k) {
    edges[k] = SmoothSegmentDistance(y, vertex(k), vertex(k + 1), 2, width);
    nearest = std::min(nearest, edges[k].distance);
  }
  // weights pi_k = exp(-(d_k - min)/mu) / Z; d = min - mu log Z; grad = sum pi g;
  // Hess = sum pi H - (sum pi g g^T - grad grad^T) / mu
  double z = 0.0;
  std::vector<double> weight(n);
  for (size_t k = 0; k < n; ++k) {
    weight[k] = std::exp(-(edges[k].distance - nearest) / mu);
    z += weight[k];
  }
  DistanceSample s;
  s.distance = nearest - mu * std::log(z);
  Mat3 second = Mat3::Zero();
  for (size_t k = 0; k < n; ++k) {
    const double pi = weight[k] / z;
    s.gradient += pi * edges[k].gradient;
    s.hessian += pi * edges[k].hessian;
    second += pi * edges[k].gradient * edges[k].gradient.transpose();
  }
  s.hessian -= (second - s.gradient * s.gradient.transpose()) / mu;
  ProjectToDim(2, s.gradient);
  ProjectToDim(2, s.hessian);
  return s;
}

void Extend(const Vec3& p, int dim, Vec3& lo, Vec3& hi) {
  for (int k = 0; k < dim; ++k) {
    lo[k] = std::min(lo[k], p[k]);
    hi[k] = std::max(hi[k], p[k]);
  }
}

}  // namespace

std::string ObstacleShapeName(ObstacleShape shape) {
  switch (shape) {
    case ObstacleShape::kSphere:
      return "sphere";
    case ObstacleShape::kBox:
      return "box";
    case ObstacleShape::kCapsule:
      return "capsule";
    case ObstacleShape::kPolygon:
      return "polygon";
    case ObstacleShape::kMesh:
      return "mesh";
  }
  return "?";
}

bool ObstacleMotion::IsStatic() const {
  return origin[0].IsConstant() && origin[1].IsConstant() && origin[2].IsConstant() &&
         rotation_angle.IsConstant();
}

Mat3 AxisAngleRotation(const Vec3& axis, double angle) {
  const Mat3 K = Skew(axis);
  return Mat3::Identity() + std::sin(angle) * K + (1.0 - std::cos(angle)) * K * K;
}

ObstaclePose EvaluateObstaclePose(const Obstacle& obstacle, double t) {
  const ObstacleMotion& m = obstacle.motion;
  const Vec3 axis = obstacle.dim == 2 ? Vec3::UnitZ() : m.rotation_axis;
  ObstaclePose pose;
  // Rot = exp(angle K), Rotdot = angle' K Rot
  const TimeSample angle = m.rotation_angle.Eval(t);
  pose.rotation = AxisAngleRotation(axis, angle.value);
  pose.rotation_dot = angle.rate * Skew(axis) * pose.rotation;
  for (int k = 0; k < obstacle.dim; ++k) {
    const TimeSample o = m.origin[k].Eval(t);
    pose.origin[k] = o.value;
    pose.origin_dot[k] = o.rate;
  }
  if (obstacle.dim == 2) {
    ProjectToDim(2, pose.rotation_dot);
    pose.rotation(2, 0) = pose.rotation(2, 1) = pose.rotation(0, 2) = pose.rotation(1, 2) = 0.0;
    pose.rotation(2, 2) = 1.0;
  }
  return pose;
}

DistanceSample ShapeDistance(const Obstacle& obstacle, const Vec3& y) {
  const int dim = obstacle.dim;
  switch (obstacle.shape) {
    case ObstacleShape::kSphere: {
      DistanceSample s = PointDistance(y - obstacle.center, dim);
      s.distance -= obstacle.radius;
      return s;
    }
    case ObstacleShape::kBox:
      return BoxDistance(obstacle, y);
    case ObstacleShape::kCapsule: {
      DistanceSample s = SegmentDistance(y, obstacle.from, obstacle.to, dim);
      s.distance -= obstacle.radius;
      return s;
    }
    case ObstacleShape::kPolygon:
      return PolygonDistance(obstacle, y);
    case ObstacleShape::kMesh:
      return obstacle.mesh->Query(y);
  }
  return {};
}

DistanceSample SmoothShapeDistance(const Obstacle& obstacle, const Vec3& y, double width) {
  if (!(width > 0.0)) return ShapeDistance(obstacle, y);
  const int dim = obstacle.dim;
  switch (obstacle.shape) {
    case ObstacleShape::kBox:
      return SmoothBoxDistance(obstacle, y, width);
    case ObstacleShape::kCapsule: {
      DistanceSample s = SmoothSegmentDistance(y, obstacle.from, obstacle.to, dim, width);
      s.distance -= obstacle.radius;
      return s;
    }
    case ObstacleShape::kPolygon:
      return SmoothPolygonDistance(obstacle, y, width);
    case ObstacleShape::kSphere:
    case ObstacleShape::kMesh:
      break;
  }
  return ShapeDistance(obstacle, y);
}

double SmoothDistanceErrorBound(const Obstacle& obstacle, double width) {
  if (!(width > 0.0)) return 0.0;
  switch (obstacle.shape) {
    case ObstacleShape::kBox:
      return 0.5 * width * std::sqrt(static_cast<double>(obstacle.dim));
    case ObstacleShape::kCapsule:
      return 0.5 * width;
    case ObstacleShape::kPolygon:
      return 0.5 * width + 0.25 * width * std::log(static_cast<double>(obstacle.vertices.size()));
    case ObstacleShape::kSphere:
    case ObstacleShape::kMesh:
      break;
  }
  return 0.0;
}

ObstacleDistance DistanceToObstacle(const Obstacle& obstacle, const ObstaclePose& pose,
                                    const Vec3& x) {
  return DistanceToObstacle(obstacle, pose, x, 0.0);
}

ObstacleDistance DistanceToObstacle(const Obstacle& obstacle, const ObstaclePose& pose,
                                    const Vec3& x, double smoothing_width) {
  const Mat3& R = pose.rotation;
  const Vec3 rel = x - pose.origin;
  const DistanceSample s = smoothing_width > 0.0
                               ? SmoothShapeDistance(obstacle, R.transpose() * rel, smoothing_width)
                               : ShapeDistance(obstacle, R.transpose() * rel);
  ObstacleDistance out;
  out.distance = s.distance;
  out.gradient = R * s.gradient;
  out.hessian = R * s.hessian * R.transpose();
  // ydot at fixed x
  const Vec3 y_dot = pose.rotation_dot.transpose() * rel - R.transpose() * pose.origin_dot;
  out.distance_rate = s.gradient.dot(y_dot);
  out.gradient_rate = pose.rotation_dot * s.gradient + R * (s.hessian * y_dot);
  ProjectToDim(obstacle.dim, out.gradient);
  ProjectToDim(obstacle.dim, out.hessian);
  ProjectToDim(obstacle.dim, out.gradient_rate);
  return out;
}

void ObstacleBounds(const Obstacle& obstacle, const ObstaclePose& pose, Vec3& lo, Vec3& hi) {
  const int dim = obstacle.dim;
  lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  auto place = [&](const Vec3& p) { return Vec3(pose.rotation * p + pose.origin); };
  double inflate = 0.0;
  switch (obstacle.shape) {
    case ObstacleShape::kSphere:
      Extend(place(obstacle.center), dim, lo, hi);
      inflate = obstacle.radius;
      break;
    case ObstacleShape::kCapsule:
      Extend(place(obstacle.from), dim, lo, hi);
      Extend(place(obstacle.to), dim, lo, hi);
      inflate = obstacle.radius;
      break;
    case ObstacleShape::kBox:
      for (int corner = 0; corner < (1 << dim); ++corner) {
        Vec3 local = Vec3::Zero();
        for (int k = 0; k < dim; ++k)
          local[k] = (corner >> k & 1) ? obstacle.half_extents[k] : -obstacle.half_extents[k];
        Extend(place(obstacle.center + obstacle.orientation * local), dim, lo, hi);
      }
      break;
    case ObstacleShape::kPolygon:
      for (const Vec2& v : obstacle.vertices) Extend(place(Vec3(v.x(), v.y(), 0.0)), dim, lo, hi);
      break;
    case ObstacleShape::kMesh: {
      Vec3 mlo, mhi;
      obstacle.mesh->Bounds(mlo, mhi);
      for (int corner = 0; corner < 8; ++corner) {
        const Vec3 local((corner & 1) ? mhi.x() : mlo.x(), (corner & 2) ? mhi.y() : mlo.y(),
                         (corner & 4) ? mhi.z() : mlo.z());
        Extend(place(local), dim, lo, hi);
      }
      break;
    }
  }
  for (int k = 0; k < dim; ++k) {
    lo[k] -= inflate;
    hi[k] += inflate;
  }
  if (dim == 2) lo.z() = hi.z() = 0.0;
}

bool IsConvexCounterClockwise(const std::vector<Vec2>& vertices) {
  const size_t n = vertices.size();
  if (n < 3) return false;
  double turning = 0.0;
  for (size_t k = 0; k < n; ++k) {
    const Vec2 a = vertices[(k + 1) % n] - vertices[k];
    const Vec2 b = vertices[(k + 2) % n] - vertices[(k + 1) % n];
    const double cross = a.x() * b.y() - a.y() * b.x();
    if (!(cross > 0.0)) return false;
    turning += std::atan2(cross, a.dot(b));
  }
  // a simple convex polygon turns once; an all-left-turn star turns twice or more
  return turning < 3.0 * std::numbers::pi;
}

void ValidateObstacle(const Obstacle& o) {
  if (o.dim != 2 && o.dim != 3) throw std::invalid_argument("obstacle dim must be 2 or 3");
  auto positive = [](double value, const char* what) {
    if (!(value > 0.0) || !std::isfinite(value))
      throw std::invalid_argument(std::string(what) + " must be positive and finite");
  };
  switch (o.shape) {
    case ObstacleShape::kSphere:
      positive(o.radius, "radius");
      break;
    case ObstacleShape::kBox:
      for (int k = 0; k < o.dim; ++k) positive(o.half_extents[k], "every half extent");
      if (!(o.orientation.transpose() * o.orientation).isIdentity(1e-9) ||
          !(o.orientation.determinant() > 0.0))
        throw std::invalid_argument("box orientation must be a rotation");
      break;
    case ObstacleShape::kCapsule:
      positive(o.radius, "radius");
      if (!((o.to - o.from).norm() > 0.0))
        throw std::invalid_argument("capsule from and to must differ");
      break;
    case ObstacleShape::kPolygon:
      if (o.dim != 2) throw std::invalid_argument("a polygon obstacle is 2D only");
      if (!IsConvexCounterClockwise(o.vertices))
        throw std::invalid_argument(
            "polygon vertices must be at least 3, convex and counter-clockwise");
      break;
    case ObstacleShape::kMesh:
      if (o.dim != 3) throw std::invalid_argument("a mesh obstacle is 3D only");
      if (!o.mesh) throw std::invalid_argument("mesh obstacle has no distance query");
      break;
  }
  if (o.dim == 3 && std::abs(o.motion.rotation_axis.norm() - 1.0) > 1e-9)
    throw std::invalid_argument("obstacle motion axis must be a unit vector");
}

}  // namespace rt
