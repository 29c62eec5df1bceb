// Tests for core/obstacle:
//  - the distance of every shape against closed-form values at chosen points (face, edge,
//    vertex, inside), in 2D and 3D;
//  - the gradient and Hessian of every shape against central differences at random points around
//    it, and the gradient is a unit vector;
//  - a moving, rotating obstacle: the partial time derivatives of the distance and its gradient
//    against central time differences at a fixed point;
//  - every row of the distance table in docs/obstacles.md section 1, written out in the test
//    from the table (shape coordinates, rotated box axes O, box-frame gradient w / |w|), equals
//    the code and central differences at a point in each nearest-feature region;
//  - the smooth distance (box, capsule, polygon): gradient and Hessian against central
//    differences, never above the exact distance and below it by at most the documented bound,
//    its Hessian continuous across the feature changes where the exact one jumps, and its time
//    derivatives on a moving, rotating obstacle against central time differences;
//  - a mesh through an injected DistanceQuery is placed by the obstacle's motion;
//  - world bounds contain the shape; convexity and orientation of polygons; validation.
#include "core/obstacle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "core/triangle_mesh.h"
#include "tests/core/test_util.h"

namespace rt {
namespace {

using testing::RandomVec;
using testing::RelErr;

Obstacle Sphere(int dim, const Vec3& c, double radius) {
  Obstacle o;
  o.shape = ObstacleShape::kSphere;
  o.dim = dim;
  o.center = c;
  o.radius = radius;
  return o;
}

Obstacle Box(int dim, const Vec3& c, const Vec3& h, const Mat3& orientation) {
  Obstacle o;
  o.shape = ObstacleShape::kBox;
  o.dim = dim;
  o.center = c;
  o.half_extents = h;
  o.orientation = orientation;
  return o;
}

Obstacle Capsule(int dim, const Vec3& a, const Vec3& b, double radius) {
  Obstacle o;
  o.shape = ObstacleShape::kCapsule;
  o.dim = dim;
  o.from = a;
  o.to = b;
  o.radius = radius;
  return o;
}

Obstacle Polygon(const std::vector<Vec2>& vertices) {
  Obstacle o;
  o.shape = ObstacleShape::kPolygon;
  o.dim = 2;
  o.vertices = vertices;
  return o;
}

/// A unit-radius sphere at the origin of its coordinates, as a mesh query would report it.
class SphereQuery : public DistanceQuery {
 public:
  DistanceSample Query(const Vec3& y) const override {
    DistanceSample s;
    const double n = y.norm();
    s.distance = n - 1.0;
    s.gradient = y / n;
    s.hessian = (Mat3::Identity() - s.gradient * s.gradient.transpose()) / n;
    return s;
  }
  void Bounds(Vec3& lo, Vec3& hi) const override {
    lo = -Vec3::Ones();
    hi = Vec3::Ones();
  }
};

std::vector<Obstacle> AllShapes(int dim) {
  std::vector<Obstacle> shapes;
  const Mat3 rot = dim == 2 ? AxisAngleRotation(Vec3::UnitZ(), 0.3)
                            : AxisAngleRotation(Vec3(0.2, -0.4, 1.0).normalized(), 0.7);
  const Vec3 z = dim == 2 ? Vec3(Vec3::Zero()) : Vec3(Vec3::UnitZ());
  shapes.push_back(Sphere(dim, Vec3(0.3, -0.2, 0.0) + 0.1 * z, 0.6));
  shapes.push_back(
      Box(dim, Vec3(-0.2, 0.4, 0.0) + 0.2 * z, Vec3(0.5, 1.2, dim == 2 ? 0.0 : 0.4), rot));
  shapes.push_back(
      Capsule(dim, Vec3(-1.0, 0.2, 0.0) - 0.3 * z, Vec3(1.5, 0.8, 0.0) + 0.5 * z, 0.3));
  if (dim == 2) shapes.push_back(Polygon({{-1.0, -0.5}, {1.2, -0.7}, {1.5, 0.6}, {-0.2, 1.4}}));
  if (dim == 3) {
    Obstacle mesh;
    mesh.shape = ObstacleShape::kMesh;
    mesh.dim = 3;
    mesh.mesh = std::make_shared<SphereQuery>();
    shapes.push_back(mesh);
  }
  return shapes;
}

// ---- closed-form values ----

TEST(Obstacle, SphereDistanceIsCenterDistanceMinusRadius) {
  const Obstacle s = Sphere(3, Vec3(1.0, 2.0, 3.0), 0.5);
  const ObstacleDistance d = DistanceToObstacle(s, ObstaclePose{}, Vec3(1.0, 2.0, 5.0));
  EXPECT_DOUBLE_EQ(d.distance, 1.5);
  EXPECT_EQ(d.gradient, Vec3(0.0, 0.0, 1.0));
  EXPECT_EQ(d.distance_rate, 0.0);
}

TEST(Obstacle, BoxDistanceToFaceEdgeVertexAndInside) {
  const Obstacle box = Box(3, Vec3::Zero(), Vec3(1.0, 2.0, 3.0), Mat3::Identity());
  EXPECT_DOUBLE_EQ(ShapeDistance(box, Vec3(1.5, 0.0, 0.0)).distance, 0.5);    // face
  EXPECT_DOUBLE_EQ(ShapeDistance(box, Vec3(4.0, 6.0, 0.0)).distance, 5.0);    // edge
  EXPECT_DOUBLE_EQ(ShapeDistance(box, Vec3(-2.0, -4.0, 5.0)).distance, 3.0);  // vertex
  EXPECT_DOUBLE_EQ(ShapeDistance(box, Vec3(0.2, 1.5, 0.0)).distance, -0.5);   // inside
  EXPECT_EQ(ShapeDistance(box, Vec3(0.2, 1.5, 0.0)).gradient, Vec3(0.0, 1.0, 0.0));
  // a rotated 2D box: the point on its rotated x axis
  const double angle = 0.4;
  const Obstacle box2 =
      Box(2, Vec3(1.0, 1.0, 0.0), Vec3(1.0, 0.5, 0.0), AxisAngleRotation(Vec3::UnitZ(), angle));
  const Vec3 p = Vec3(1.0, 1.0, 0.0) + 3.0 * Vec3(std::cos(angle), std::sin(angle), 0.0);
  EXPECT_NEAR(ShapeDistance(box2, p).distance, 2.0, 1e-12);
}

TEST(Obstacle, CapsuleAndPolygonDistances) {
  const Obstacle capsule = Capsule(2, Vec3(0.0, 0.0, 0.0), Vec3(4.0, 0.0, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(ShapeDistance(capsule, Vec3(2.0, 3.0, 0.0)).distance, 2.5);  // side
  EXPECT_DOUBLE_EQ(ShapeDistance(capsule, Vec3(7.0, 4.0, 0.0)).distance, 4.5);  // cap
  const Obstacle square = Polygon({{0.0, 0.0}, {2.0, 0.0}, {2.0, 2.0}, {0.0, 2.0}});
  EXPECT_DOUBLE_EQ(ShapeDistance(square, Vec3(1.0, 3.0, 0.0)).distance, 1.0);
  EXPECT_DOUBLE_EQ(ShapeDistance(square, Vec3(5.0, 6.0, 0.0)).distance, 5.0);
  EXPECT_DOUBLE_EQ(ShapeDistance(square, Vec3(1.0, 1.5, 0.0)).distance, -0.5);
}

// ---- derivatives ----

TEST(Obstacle, GradientAndHessianMatchCentralDifferencesForEveryShape) {
  const double h = 1e-5;
  for (int dim : {2, 3}) {
    SplitMix64 rng(11 + dim);
    for (const Obstacle& o : AllShapes(dim)) {
      int tested = 0;
      for (int trial = 0; trial < 400 && tested < 60; ++trial) {
        const Vec3 y = RandomVec(rng, -3.0, 3.0, dim);
        const DistanceSample s = ShapeDistance(o, y);
        if (std::abs(s.distance) < 0.05) continue;  // stay off the surface itself
        ++tested;
        auto f = [&](const Vec3& p) { return ShapeDistance(o, p).distance; };
        auto grad = [&](const Vec3& p) { return ShapeDistance(o, p).gradient; };
        const Vec3 g_fd = testing::FdGradient(f, y, dim, h);
        const Mat3 h_fd = testing::FdJacobian(grad, y, dim, h);
        EXPECT_LT(RelErr(s.gradient, g_fd), 1e-6)
            << ObstacleShapeName(o.shape) << " dim " << dim << " at " << y.transpose();
        EXPECT_LT(RelErr(s.hessian, h_fd), 1e-5)
            << ObstacleShapeName(o.shape) << " dim " << dim << " at " << y.transpose() << "\n"
            << s.hessian << "\nvs FD\n"
            << h_fd;
        EXPECT_NEAR(s.gradient.norm(), 1.0, 1e-12);
        if (dim == 2) {
          EXPECT_EQ(s.gradient.z(), 0.0);
          EXPECT_EQ(s.hessian.row(2).norm() + s.hessian.col(2).norm(), 0.0);
        }
      }
      EXPECT_GT(tested, 30) << ObstacleShapeName(o.shape);
    }
  }
}

/// One row of the table: the formulas of docs/obstacles.md section 1 at a point.
struct TableRow {
  const char* feature;
  Obstacle obstacle;
  Vec3 y;
  double d;
  Vec3 g;
  Mat3 H;
};

/// The table's rows in 2D and 3D, each at a point inside its nearest-feature region.
std::vector<TableRow> DistanceTableRows() {
  std::vector<TableRow> rows;
  const Mat3 I = Mat3::Identity();
  auto outer = [](const Vec3& a) -> Mat3 { return a * a.transpose(); };
  auto flat = [](Mat3 m) {  // 2D: no z row or column
    m.row(2).setZero();
    m.col(2).setZero();
    return m;
  };
  // sphere / circle: d = |u| - rho, g = u/|u|, H = (I - g g^T)/|u|
  for (const Vec3& y : {Vec3(1.9, 0.7, -0.4), Vec3(0.5, -0.1, 0.2)}) {  // outside, inside
    const Vec3 c(0.3, -0.2, 0.1);
    const Vec3 u = y - c, g = u.normalized();
    rows.push_back({"sphere", Sphere(3, c, 0.6), y, u.norm() - 0.6, g, (I - outer(g)) / u.norm()});
    const Vec3 y2(y.x(), y.y(), 0.0), c2(c.x(), c.y(), 0.0);
    const Vec3 u2 = y2 - c2, g2 = u2.normalized();
    rows.push_back(
        {"circle", Sphere(2, c2, 0.6), y2, u2.norm() - 0.6, g2, flat((I - outer(g2)) / u2.norm())});
  }
  // capsule: interior of the segment (I - e e^T - g g^T)/|u|, or a sphere at an end point
  {
    const Vec3 a(-1.0, 0.2, -0.3), b(1.5, 0.8, 0.5);
    const Vec3 e = (b - a).normalized();
    const Vec3 y(0.1, 1.6, -0.2);
    const Vec3 u = (y - a) - (y - a).dot(e) * e, g = u.normalized();
    rows.push_back({"capsule interior", Capsule(3, a, b, 0.3), y, u.norm() - 0.3, g,
                    (I - outer(e) - outer(g)) / u.norm()});
    const Vec3 y_end = b + 0.9 * e + Vec3(0.1, -0.2, 0.3);
    const Vec3 u_end = y_end - b, g_end = u_end.normalized();
    rows.push_back({"capsule end", Capsule(3, a, b, 0.3), y_end, u_end.norm() - 0.3, g_end,
                    (I - outer(g_end)) / u_end.norm()});
    const Vec3 a2(-1.0, 0.2, 0.0), b2(1.5, 0.8, 0.0), e2 = (b2 - a2).normalized();
    const Vec3 y2(0.1, 1.6, 0.0);
    const Vec3 u2 = (y2 - a2) - (y2 - a2).dot(e2) * e2, g2 = u2.normalized();
    rows.push_back({"2D capsule interior", Capsule(2, a2, b2, 0.3), y2, u2.norm() - 0.3, g2,
                    flat((I - outer(e2) - outer(g2)) / u2.norm())});
  }
  // box (centre c, half extents h, axes O): q = O^T (y - c), e_k = |q_k| - h_k; outside
  // w_k = sign(q_k) max(e_k, 0), d = |w|, g_y = O w/|w|, H_y = O (P - g_b g_b^T) O^T / |w| with
  // the box-frame gradient g_b = w/|w| and P = diag(e_k > 0); inside d = max_k e_k,
  // g_y = sign(q_k*) O u_k* (u_k the unit vector of axis k), H_y = 0
  for (int dim : {2, 3}) {
    const Mat3 O = dim == 2 ? AxisAngleRotation(Vec3::UnitZ(), 0.7)
                            : AxisAngleRotation(Vec3(0.2, -0.4, 1.0).normalized(), 0.9);
    const Vec3 c = dim == 2 ? Vec3(-0.2, 0.4, 0.0) : Vec3(-0.2, 0.4, 0.3);
    const Vec3 h(0.5, 1.2, dim == 2 ? 0.0 : 0.4);
    const Obstacle box = Box(dim, c, h, O);
    struct Local {
      const char* feature;
      Vec3 q;
    };
    std::vector<Local> points = {{"box face", Vec3(0.9, 0.3, 0.1)},
                                 {"box vertex", Vec3(-0.8, 1.6, 0.7)},
                                 {"box inside", Vec3(0.1, -1.0, 0.05)}};
    if (dim == 3) points.push_back({"box edge", Vec3(0.8, -1.5, 0.1)});
    for (Local p : points) {
      if (dim == 2) p.q.z() = 0.0;
      Vec3 e = Vec3::Zero(), w = Vec3::Zero();
      Mat3 P = Mat3::Zero();
      bool outside = false;
      for (int k = 0; k < dim; ++k) {
        e[k] = std::abs(p.q[k]) - h[k];
        if (e[k] > 0.0) {
          w[k] = (p.q[k] >= 0.0 ? 1.0 : -1.0) * e[k];
          P(k, k) = 1.0;
          outside = true;
        }
      }
      TableRow row{p.feature, box, c + O * p.q, 0.0, Vec3::Zero(), Mat3::Zero()};
      if (outside) {
        const Vec3 g_b = w / w.norm();
        row.d = w.norm();
        row.g = O * g_b;
        row.H = O * (P - outer(g_b)) * O.transpose() / w.norm();
      } else {
        int k_star = 0;
        for (int k = 1; k < dim; ++k)
          if (e[k] > e[k_star]) k_star = k;
        row.d = e[k_star];
        row.g = (p.q[k_star] >= 0.0 ? 1.0 : -1.0) * O.col(k_star);
      }
      if (dim == 2) row.H = flat(row.H);
      rows.push_back(row);
    }
  }
  // convex polygon: inside the nearest edge line max_k n_k . (y - v_k), g = n_k*, H = 0;
  // outside the nearest edge segment as a capsule of radius 0
  {
    const Obstacle poly = Polygon({{-1.0, -0.5}, {1.2, -0.7}, {1.5, 0.6}, {-0.2, 1.4}});
    const Vec3 v1(1.2, -0.7, 0.0), v2(1.5, 0.6, 0.0);
    const Vec3 edge = (v2 - v1).normalized(), n(edge.y(), -edge.x(), 0.0);
    rows.push_back({"polygon inside", poly, Vec3(1.1, 0.1, 0.0), n.dot(Vec3(1.1, 0.1, 0.0) - v1), n,
                    Mat3::Zero()});
    const Vec3 y_edge = v1 + 0.4 * (v2 - v1) + 0.7 * n;
    rows.push_back(
        {"polygon edge", poly, y_edge, 0.7, n, flat((I - outer(edge) - outer(n)) / 0.7)});
    const Vec3 y_vertex = v2 + Vec3(0.5, 0.3, 0.0), g_v = (y_vertex - v2).normalized();
    rows.push_back({"polygon vertex", poly, y_vertex, (y_vertex - v2).norm(), g_v,
                    flat((I - outer(g_v)) / (y_vertex - v2).norm())});
  }
  // closed mesh (the unit tetrahedron, outward counter-clockwise faces): the nearest triangle's
  // face (H = 0), edge ((I - e e^T - g g^T)/d) or vertex ((I - g g^T)/d), d = |y - p|
  {
    TriangleMesh tet;
    tet.vertices = {Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
    tet.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    Obstacle mesh;
    mesh.shape = ObstacleShape::kMesh;
    mesh.dim = 3;
    mesh.mesh = std::make_shared<TriangleMeshDistance>(tet);
    const Vec3 n = Vec3::Ones().normalized();
    rows.push_back({"mesh face", mesh, Vec3::Constant(1.0 / 3.0) + 0.5 * n, 0.5, n, Mat3::Zero()});
    const Vec3 u_edge(0.0, -0.4, -0.3), g_edge = u_edge.normalized();  // nearest (0.5, 0, 0)
    rows.push_back({"mesh edge", mesh, Vec3(0.5, 0.0, 0.0) + u_edge, 0.5, g_edge,
                    (I - outer(Vec3::UnitX()) - outer(g_edge)) / 0.5});
    const Vec3 y_vertex(-0.3, -0.2, -0.4), g_vertex = y_vertex.normalized();
    rows.push_back({"mesh vertex", mesh, y_vertex, y_vertex.norm(), g_vertex,
                    (I - outer(g_vertex)) / y_vertex.norm()});
    rows.push_back({"mesh inside", mesh, Vec3(0.1, 0.2, 0.15), -0.1, -Vec3::UnitX(), Mat3::Zero()});
  }
  return rows;
}

TEST(Obstacle, EveryRowOfTheDistanceTableEqualsTheCodeAndCentralDifferences) {
  const double h = 1e-5;
  for (const TableRow& row : DistanceTableRows()) {
    const int dim = row.obstacle.dim;
    const DistanceSample s = ShapeDistance(row.obstacle, row.y);
    EXPECT_NEAR(s.distance, row.d, 1e-12) << row.feature;
    EXPECT_LT(RelErr(s.gradient, row.g), 1e-12) << row.feature;
    EXPECT_LT(RelErr(s.hessian, row.H), 1e-12) << row.feature << "\n"
                                               << s.hessian << "\nvs the table\n"
                                               << row.H;
    auto f = [&](const Vec3& p) { return ShapeDistance(row.obstacle, p).distance; };
    auto grad = [&](const Vec3& p) { return ShapeDistance(row.obstacle, p).gradient; };
    EXPECT_LT(RelErr(row.g, testing::FdGradient(f, row.y, dim, h)), 1e-6) << row.feature;
    EXPECT_LT(RelErr(row.H, testing::FdJacobian(grad, row.y, dim, h)), 1e-5) << row.feature;
  }
}

TEST(Obstacle, MovingObstacleTimeDerivativesMatchCentralDifferences) {
  const double h = 1e-5;
  for (int dim : {2, 3}) {
    SplitMix64 rng(40 + dim);
    for (Obstacle o : AllShapes(dim)) {
      o.motion.origin[0] = TimeFunction::Ramp(0.3, 0.4) + TimeFunction::Sinusoid(0, 0.5, 0.2, 0);
      o.motion.origin[1] = TimeFunction::Sinusoid(-0.2, 0.7, 0.1, 0.4);
      if (dim == 3) {
        o.motion.origin[2] = TimeFunction::Ramp(0.1, -0.2);
        o.motion.rotation_axis = Vec3(-0.3, 0.8, 0.5).normalized();
      }
      o.motion.rotation_angle = TimeFunction::Ramp(0.2, 0.6);
      ASSERT_FALSE(o.motion.IsStatic());
      int tested = 0;
      for (int trial = 0; trial < 200 && tested < 30; ++trial) {
        const Vec3 x = RandomVec(rng, -3.5, 3.5, dim);
        const double t = rng.Uniform(0.0, 4.0);
        const ObstacleDistance d = DistanceToObstacle(o, EvaluateObstaclePose(o, t), x);
        if (std::abs(d.distance) < 0.05) continue;
        ++tested;
        auto dist = [&](double tt) {
          return DistanceToObstacle(o, EvaluateObstaclePose(o, tt), x).distance;
        };
        auto grad = [&](double tt) {
          return DistanceToObstacle(o, EvaluateObstaclePose(o, tt), x).gradient;
        };
        EXPECT_LT(RelErr(d.distance_rate, testing::CentralDiff(dist, t, h)), 1e-6)
            << ObstacleShapeName(o.shape) << " dim " << dim;
        EXPECT_LT(RelErr(d.gradient_rate, testing::CentralDiffVec(grad, t, h)), 1e-5)
            << ObstacleShapeName(o.shape) << " dim " << dim;
        // world gradient and Hessian of the placed obstacle too
        auto f = [&](const Vec3& p) {
          return DistanceToObstacle(o, EvaluateObstaclePose(o, t), p).distance;
        };
        auto g = [&](const Vec3& p) {
          return DistanceToObstacle(o, EvaluateObstaclePose(o, t), p).gradient;
        };
        EXPECT_LT(RelErr(d.gradient, testing::FdGradient(f, x, dim, h)), 1e-6);
        EXPECT_LT(RelErr(d.hessian, testing::FdJacobian(g, x, dim, h)), 1e-5);
      }
      EXPECT_GT(tested, 15);
    }
  }
}

// ---- smooth distance ----

TEST(SmoothObstacleDistance, DerivativesMatchCentralDifferencesAndItNeverExceedsTheDistance) {
  const double h = 1e-5;
  for (const double width : {0.05, 0.3}) {
    for (int dim : {2, 3}) {
      SplitMix64 rng(17 + dim);
      for (const Obstacle& o : AllShapes(dim)) {
        const double bound = SmoothDistanceErrorBound(o, width);
        int tested = 0;
        double largest_shortfall = 0.0;
        for (int trial = 0; trial < 3000 && tested < 200; ++trial) {
          const Vec3 y = RandomVec(rng, -3.0, 3.0, dim);
          const DistanceSample exact = ShapeDistance(o, y);
          if (exact.distance < 0.05) continue;  // outside, off the surface
          ++tested;
          const DistanceSample s = SmoothShapeDistance(o, y, width);
          EXPECT_LE(s.distance, exact.distance + 1e-12) << ObstacleShapeName(o.shape);
          EXPECT_GE(s.distance, exact.distance - bound - 1e-12) << ObstacleShapeName(o.shape);
          largest_shortfall = std::max(largest_shortfall, exact.distance - s.distance);
          if (s.distance < 0.02) continue;  // the FD stencil must stay off the shape
          auto f = [&](const Vec3& p) { return SmoothShapeDistance(o, p, width).distance; };
          auto grad = [&](const Vec3& p) { return SmoothShapeDistance(o, p, width).gradient; };
          EXPECT_LT(RelErr(s.gradient, testing::FdGradient(f, y, dim, h)), 1e-6)
              << ObstacleShapeName(o.shape) << " dim " << dim << " at " << y.transpose();
          EXPECT_LT(RelErr(s.hessian, testing::FdJacobian(grad, y, dim, h)), 1e-4)
              << ObstacleShapeName(o.shape) << " dim " << dim << " at " << y.transpose();
          EXPECT_LE(s.gradient.norm(), 1.0 + 1e-12);
          if (dim == 2) {
            EXPECT_EQ(s.hessian.row(2).norm() + s.hessian.col(2).norm(), 0.0);
          }
        }
        EXPECT_GT(tested, 100) << ObstacleShapeName(o.shape);
        // the bound is reached within a factor of three (it is not loose), or the shape is exact
        if (bound > 0.0) {
          EXPECT_GT(largest_shortfall, bound / 3.0) << ObstacleShapeName(o.shape);
        } else {
          EXPECT_EQ(largest_shortfall, 0.0) << ObstacleShapeName(o.shape);
        }
      }
    }
  }
}

TEST(SmoothObstacleDistance, HessianIsContinuousAcrossFeatureChangesWhereTheExactOneJumps) {
  const double width = 0.1, eps = 1e-7;
  struct Crossing {
    const char* where;
    Obstacle o;
    Vec3 y, across;  // a point on a feature border and the direction across it
  };
  const Mat3 rot = AxisAngleRotation(Vec3::UnitZ(), 0.5);
  const Obstacle box2 = Box(2, Vec3(0.3, -0.2, 0.0), Vec3(1.0, 0.5, 0.0), rot);
  const Obstacle box3 = Box(3, Vec3::Zero(), Vec3(1.0, 0.5, 0.7), Mat3::Identity());
  const Obstacle capsule = Capsule(3, Vec3(-1.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0), 0.2);
  const Obstacle pentagon =
      Polygon({{1.0, 0.0}, {0.309, 0.951}, {-0.809, 0.588}, {-0.809, -0.588}, {0.309, -0.951}});
  const Vec3 v1(1.0, 0.0, 0.0), v2(0.309, 0.951, 0.0);
  const Vec3 edge = (v2 - v1).normalized(), n(edge.y(), -edge.x(), 0.0);
  const std::vector<Crossing> crossings = {
      // face to vertex region of a rotated 2D box: q = (1.4, 0.5) in its axes
      {"2D box face/vertex", box2, Vec3(0.3, -0.2, 0.0) + rot * Vec3(1.4, 0.5, 0.0),
       rot * Vec3(0.0, 1.0, 0.0)},
      // face to edge region of a 3D box
      {"3D box face/edge", box3, Vec3(1.4, 0.5, 0.2), Vec3(0.0, 1.0, 0.0)},
      // segment interior to end cap of a capsule
      {"capsule side/cap", capsule, Vec3(1.0, 0.5, 0.3), Vec3(1.0, 0.0, 0.0)},
      // edge strip to vertex wedge of a pentagon
      {"pentagon edge/vertex", pentagon, v2 + 0.4 * n, edge},
  };
  for (const Crossing& c : crossings) {
    const Mat3 exact_jump = ShapeDistance(c.o, c.y + eps * c.across).hessian -
                            ShapeDistance(c.o, c.y - eps * c.across).hessian;
    const Mat3 smooth_jump = SmoothShapeDistance(c.o, c.y + eps * c.across, width).hessian -
                             SmoothShapeDistance(c.o, c.y - eps * c.across, width).hessian;
    EXPECT_GT(exact_jump.cwiseAbs().maxCoeff(), 0.5) << c.where;  // 1/d: the exact one jumps
    EXPECT_LT(smooth_jump.cwiseAbs().maxCoeff(), 1e-5) << c.where;
  }
}

TEST(SmoothObstacleDistance, MovingObstacleTimeDerivativesMatchCentralDifferences) {
  const double h = 1e-5, width = 0.2;
  for (int dim : {2, 3}) {
    SplitMix64 rng(140 + dim);
    for (Obstacle o : AllShapes(dim)) {
      o.motion.origin[0] = TimeFunction::Ramp(0.3, 0.4);
      o.motion.origin[1] = TimeFunction::Sinusoid(-0.2, 0.7, 0.1, 0.4);
      if (dim == 3) o.motion.rotation_axis = Vec3(-0.3, 0.8, 0.5).normalized();
      o.motion.rotation_angle = TimeFunction::Ramp(0.2, 0.6);
      int tested = 0;
      for (int trial = 0; trial < 400 && tested < 30; ++trial) {
        const Vec3 x = RandomVec(rng, -3.5, 3.5, dim);
        const double t = rng.Uniform(0.0, 4.0);
        const ObstacleDistance d = DistanceToObstacle(o, EvaluateObstaclePose(o, t), x, width);
        if (d.distance < 0.05) continue;
        ++tested;
        auto dist = [&](double tt) {
          return DistanceToObstacle(o, EvaluateObstaclePose(o, tt), x, width).distance;
        };
        auto grad = [&](double tt) {
          return DistanceToObstacle(o, EvaluateObstaclePose(o, tt), x, width).gradient;
        };
        EXPECT_LT(RelErr(d.distance_rate, testing::CentralDiff(dist, t, h)), 1e-6)
            << ObstacleShapeName(o.shape) << " dim " << dim;
        EXPECT_LT(RelErr(d.gradient_rate, testing::CentralDiffVec(grad, t, h)), 1e-5)
            << ObstacleShapeName(o.shape) << " dim " << dim;
      }
      EXPECT_GT(tested, 15);
    }
  }
}

TEST(SmoothObstacleDistance, ZeroWidthIsTheExactDistanceBitForBit) {
  for (int dim : {2, 3}) {
    SplitMix64 rng(77 + dim);
    for (const Obstacle& o : AllShapes(dim))
      for (int trial = 0; trial < 50; ++trial) {
        const Vec3 x = RandomVec(rng, -3.0, 3.0, dim);
        const ObstacleDistance a = DistanceToObstacle(o, ObstaclePose{}, x);
        const ObstacleDistance b = DistanceToObstacle(o, ObstaclePose{}, x, 0.0);
        EXPECT_EQ(a.distance, b.distance);
        EXPECT_EQ(a.gradient, b.gradient);
        EXPECT_EQ(a.hessian, b.hessian);
      }
  }
}

TEST(Obstacle, MeshQueryIsPlacedByTheMotion) {
  Obstacle mesh;
  mesh.shape = ObstacleShape::kMesh;
  mesh.dim = 3;
  mesh.mesh = std::make_shared<SphereQuery>();
  mesh.motion.origin[0] = TimeFunction::Ramp(0.0, 2.0);
  // at t = 1.5 the unit sphere is centred at x = 3
  const ObstacleDistance d =
      DistanceToObstacle(mesh, EvaluateObstaclePose(mesh, 1.5), Vec3(3.0, 0.0, 4.0));
  EXPECT_DOUBLE_EQ(d.distance, 3.0);
  // it approaches along x: d' = -2 (x - o) . e_x / |x - o| = 0 straight above, -1.2 off axis
  const ObstacleDistance d2 =
      DistanceToObstacle(mesh, EvaluateObstaclePose(mesh, 1.5), Vec3(6.0, 0.0, 4.0));
  EXPECT_NEAR(d2.distance_rate, -2.0 * 3.0 / 5.0, 1e-12);
}

// ---- bounds, polygons, validation ----

TEST(Obstacle, BoundsContainTheShape) {
  for (int dim : {2, 3}) {
    SplitMix64 rng(70 + dim);
    for (Obstacle o : AllShapes(dim)) {
      o.motion.origin[0] = TimeFunction::Constant(0.7);
      o.motion.rotation_angle = TimeFunction::Constant(1.1);
      const ObstaclePose pose = EvaluateObstaclePose(o, 0.0);
      Vec3 lo, hi;
      ObstacleBounds(o, pose, lo, hi);
      for (int trial = 0; trial < 2000; ++trial) {
        const Vec3 x = RandomVec(rng, -5.0, 5.0, dim);
        if (DistanceToObstacle(o, pose, x).distance > 0.0) continue;
        for (int k = 0; k < dim; ++k) {
          EXPECT_GE(x[k], lo[k] - 1e-12) << ObstacleShapeName(o.shape);
          EXPECT_LE(x[k], hi[k] + 1e-12) << ObstacleShapeName(o.shape);
        }
      }
    }
  }
}

TEST(Obstacle, PolygonMustBeConvexAndCounterClockwise) {
  EXPECT_TRUE(IsConvexCounterClockwise({{8, 1}, {9, 1}, {8.5, 2.5}}));
  EXPECT_FALSE(IsConvexCounterClockwise({{8, 1}, {8.5, 2.5}, {9, 1}}));                // CW
  EXPECT_FALSE(IsConvexCounterClockwise({{0, 0}, {2, 0}, {1, 0.5}, {2, 2}, {0, 2}}));  // notch
  EXPECT_FALSE(IsConvexCounterClockwise({{0, 0}, {1, 0}}));
  EXPECT_FALSE(IsConvexCounterClockwise({{0, 0}, {1, 0}, {2, 0}}));  // collinear
  // a pentagram's vertices taken in star order turn left every time but wind twice
  std::vector<Vec2> star;
  for (int k = 0; k < 5; ++k) {
    const double a = 2.0 * std::numbers::pi * (2 * k) / 5.0;
    star.emplace_back(std::cos(a), std::sin(a));
  }
  EXPECT_FALSE(IsConvexCounterClockwise(star));
}

TEST(Obstacle, ValidateObstacle) {
  EXPECT_NO_THROW(ValidateObstacle(Sphere(2, Vec3::Zero(), 1.0)));
  EXPECT_THROW(ValidateObstacle(Sphere(2, Vec3::Zero(), 0.0)), std::invalid_argument);
  EXPECT_THROW(ValidateObstacle(Capsule(2, Vec3::Zero(), Vec3::Zero(), 0.2)),
               std::invalid_argument);
  EXPECT_THROW(ValidateObstacle(Box(2, Vec3::Zero(), Vec3(1.0, -1.0, 0.0), Mat3::Identity())),
               std::invalid_argument);
  Obstacle poly = Polygon({{0, 0}, {0, 1}, {1, 0}});
  EXPECT_THROW(ValidateObstacle(poly), std::invalid_argument);
  Obstacle mesh;
  mesh.shape = ObstacleShape::kMesh;
  mesh.dim = 3;
  EXPECT_THROW(ValidateObstacle(mesh), std::invalid_argument);
  mesh.mesh = std::make_shared<SphereQuery>();
  EXPECT_NO_THROW(ValidateObstacle(mesh));
  mesh.motion.rotation_axis = Vec3(1.0, 1.0, 0.0);
  EXPECT_THROW(ValidateObstacle(mesh), std::invalid_argument);
}

}  // namespace
}  // namespace rt
