#pragma once
/// Obstacles of the environment: shapes, their rigid motion, and the exact distance from a point
/// to each of them with its gradient, Hessian and time derivatives (docs/obstacles.md).
///
/// An obstacle is a shape written in its own coordinates p, placed in the world by a rigid
/// motion x = Rot(t) p + o(t) (both the identity for a static obstacle). Its signed distance is
///   d(x, t) = d_shape(y),  y = Rot(t)^T (x - o(t))   (m, negative inside),
/// so that with g_y = grad_y d_shape and H_y = Hess_y d_shape
///   grad_x d = Rot g_y,  Hess_x d = Rot H_y Rot^T,
///   d/dt d |_x = g_y . ydot,  d/dt grad_x d |_x = Rotdot g_y + Rot H_y ydot,
///   ydot |_x = Rotdot^T (x - o) - Rot^T odot.
/// The gradient is the unit direction from the nearest surface point (outside). The Hessian is
/// exact wherever the nearest feature (face, edge, vertex) does not change; across such borders
/// the gradient stays continuous outside the shape, only the Hessian jumps.
///
/// Meshes are measured through DistanceQuery (core/triangle_mesh.h), whose nearest-triangle
/// search physics/ implements with FCL and app/sim injects, so core/ never includes a geometry
/// library.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/time_function.h"
#include "core/types.h"

namespace rt {

enum class ObstacleShape {
  kSphere,   ///< a circle in 2D: center, radius
  kBox,      ///< center, half extents, orientation
  kCapsule,  ///< segment from-to inflated by radius (a wall segment)
  kPolygon,  ///< 2D convex polygon, counter-clockwise vertices
  kMesh,     ///< 3D closed triangle mesh, through a DistanceQuery
};

/// "sphere", "box", "capsule", "polygon", "mesh".
std::string ObstacleShapeName(ObstacleShape shape);

/// Signed distance (m), its gradient (unit, 1) and Hessian (1/m) at one point.
struct DistanceSample {
  double distance = 0.0;
  Vec3 gradient = Vec3::Zero();
  Mat3 hessian = Mat3::Zero();
};

struct TriangleMesh;

/// Distance to a shape in its own coordinates (core/triangle_mesh.h for meshes, whose nearest
/// triangle physics/ finds with FCL). Implementations must be thread-safe for concurrent const
/// calls.
class DistanceQuery {
 public:
  virtual ~DistanceQuery() = default;
  /// Signed distance from the point y (shape coordinates, m) with gradient and Hessian.
  virtual DistanceSample Query(const Vec3& y) const = 0;
  /// Axis-aligned bounds of the shape in its own coordinates (m).
  virtual void Bounds(Vec3& lo, Vec3& hi) const = 0;
  /// The triangles of a mesh query (shape coordinates), for drawing and for other libraries'
  /// copies; null when the query has none.
  virtual const TriangleMesh* Triangles() const { return nullptr; }
};

/// Rigid motion of an obstacle: x = Rot(t) p + o(t), Rot(t) = exp(angle(t) [axis]x).
struct ObstacleMotion {
  std::array<TimeFunction, 3> origin;  ///< o(t) per axis, m (z unused in 2D)
  TimeFunction rotation_angle;         ///< rad, about rotation_axis (z in 2D)
  Vec3 rotation_axis = Vec3::UnitZ();  ///< unit axis, 3D only
  /// True when neither the origin nor the angle depends on time.
  bool IsStatic() const;
};

/// One obstacle (immutable model). Only the fields of its shape are used.
struct Obstacle {
  ObstacleShape shape = ObstacleShape::kSphere;
  int dim = 2;
  Vec3 center = Vec3::Zero();                   ///< sphere, box: m
  double radius = 0.0;                          ///< sphere, capsule: m
  Vec3 half_extents = Vec3::Zero();             ///< box: m (z unused in 2D)
  Mat3 orientation = Mat3::Identity();          ///< box: columns are its axes in shape coordinates
  Vec3 from = Vec3::Zero(), to = Vec3::Zero();  ///< capsule segment, m
  std::vector<Vec2> vertices;                   ///< polygon, counter-clockwise, convex, m
  std::shared_ptr<const DistanceQuery> mesh;    ///< mesh distance (shape coordinates)
  std::string mesh_file;                        ///< mesh: where it came from (for messages)
  ObstacleMotion motion;
};

/// Rotation exp(angle [axis]x) (axis unit; z in 2D).
Mat3 AxisAngleRotation(const Vec3& axis, double angle);

/// An obstacle's placement and its rate at one instant.
struct ObstaclePose {
  Mat3 rotation = Mat3::Identity(), rotation_dot = Mat3::Zero();
  Vec3 origin = Vec3::Zero(), origin_dot = Vec3::Zero();
};

/// Pose at time t (s).
ObstaclePose EvaluateObstaclePose(const Obstacle& obstacle, double t);

/// Signed distance of a point in shape coordinates (m) with gradient and Hessian.
DistanceSample ShapeDistance(const Obstacle& obstacle, const Vec3& y);

/// A smooth (C2 outside the shape) distance that never exceeds the exact one, for the smooth
/// obstacle potential (docs/obstacles.md section 2a), width w > 0 (m): a box's and a capsule's
/// excesses go through a C2 positive part of width w, a polygon takes the soft minimum
/// (temperature w/4) of its edges' smooth segment distances; spheres and meshes are exact.
/// Inside the shape it is the exact signed distance. w <= 0: ShapeDistance.
DistanceSample SmoothShapeDistance(const Obstacle& obstacle, const Vec3& y, double width);

/// Largest amount by which SmoothShapeDistance falls short of the exact distance outside (m):
/// w sqrt(dim)/2 (box), w/2 (capsule), w/2 + (w/4) ln(vertices) (polygon), 0 (sphere, mesh).
double SmoothDistanceErrorBound(const Obstacle& obstacle, double width);

/// World distance at (x, t) with its partial time derivatives at fixed x.
struct ObstacleDistance {
  double distance = 0.0;              ///< d, m
  Vec3 gradient = Vec3::Zero();       ///< grad_x d, unit
  Mat3 hessian = Mat3::Zero();        ///< Hess_x d, 1/m
  double distance_rate = 0.0;         ///< partial d / partial t at fixed x, m/s
  Vec3 gradient_rate = Vec3::Zero();  ///< partial grad_x d / partial t at fixed x, 1/s
};

/// Distance from the world point x (m) to the obstacle placed at `pose`.
ObstacleDistance DistanceToObstacle(const Obstacle& obstacle, const ObstaclePose& pose,
                                    const Vec3& x);

/// As above, with SmoothShapeDistance of width `smoothing_width` (0: exact, the same code).
ObstacleDistance DistanceToObstacle(const Obstacle& obstacle, const ObstaclePose& pose,
                                    const Vec3& x, double smoothing_width);

/// World axis-aligned bounds of the obstacle placed at `pose` (m).
void ObstacleBounds(const Obstacle& obstacle, const ObstaclePose& pose, Vec3& lo, Vec3& hi);

/// Throws std::invalid_argument naming the rule an obstacle breaks (positive radii and half
/// extents, a capsule of non-zero length, a polygon of >= 3 convex counter-clockwise vertices in
/// 2D, a mesh with a query in 3D, an orthonormal box orientation, a unit motion axis).
void ValidateObstacle(const Obstacle& obstacle);

/// True when the polygon's vertices are strictly convex and counter-clockwise.
bool IsConvexCounterClockwise(const std::vector<Vec2>& vertices);

}  // namespace rt
