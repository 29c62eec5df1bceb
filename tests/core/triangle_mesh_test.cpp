// Tests for core/triangle_mesh:
//  - a cube mesh gives the same signed distance, gradient and Hessian as the analytic box,
//    outside and inside, at random points;
//  - a tetrahedron's gradient and Hessian against central differences; winding numbers;
//  - CheckClosed accepts closed meshes and names the open edge of an open one;
//  - with an injected NearestTriangleSearch (here a plain loop standing in for physics/'s FCL
//    BVH) the pseudo-normal sign, distance, gradient and Hessian equal the reference's, and the
//    derivatives match central differences, on a concave mesh.
#include "core/triangle_mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>

#include "tests/core/test_util.h"

namespace rt {
namespace {

using testing::RandomVec;
using testing::RelErr;

/// Axis-aligned cube [-h, h]^3 with outward counter-clockwise faces.
TriangleMesh Cube(const Vec3& h) {
  TriangleMesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(),
                            (k & 4) ? h.z() : -h.z());
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TEST(TriangleMesh, CubeMatchesTheAnalyticBox) {
  const Vec3 h(0.5, 1.0, 0.7);
  const TriangleMeshDistance mesh(Cube(h));
  Obstacle box;
  box.shape = ObstacleShape::kBox;
  box.dim = 3;
  box.half_extents = h;
  SplitMix64 rng(5);
  int inside = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 y = RandomVec(rng, -2.0, 2.0, 3);
    const DistanceSample a = mesh.Query(y), b = ShapeDistance(box, y);
    if (std::abs(b.distance) < 0.02) continue;
    if (b.distance < 0.0) ++inside;
    EXPECT_NEAR(a.distance, b.distance, 1e-12) << y.transpose();
    EXPECT_LT(RelErr(a.gradient, b.gradient), 1e-12) << y.transpose();
    EXPECT_LT(RelErr(a.hessian, b.hessian), 1e-10) << y.transpose();
  }
  EXPECT_GT(inside, 10);
}

TEST(TriangleMesh, TetrahedronDerivativesAndWindingNumber) {
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  ASSERT_EQ(CheckClosed(m), "");
  const TriangleMeshDistance mesh(m);
  EXPECT_NEAR(mesh.WindingNumber(Vec3(0.1, 0.1, 0.1)), 1.0, 1e-12);
  EXPECT_NEAR(mesh.WindingNumber(Vec3(2.0, 1.0, -1.0)), 0.0, 1e-12);
  SplitMix64 rng(8);
  const double step = 1e-5;
  int tested = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 y = RandomVec(rng, -1.0, 2.0, 3);
    const DistanceSample s = mesh.Query(y);
    if (std::abs(s.distance) < 0.02) continue;
    ++tested;
    auto f = [&](const Vec3& p) { return mesh.Query(p).distance; };
    auto g = [&](const Vec3& p) { return mesh.Query(p).gradient; };
    EXPECT_LT(RelErr(s.gradient, testing::FdGradient(f, y, 3, step)), 1e-6) << y.transpose();
    EXPECT_LT(RelErr(s.hessian, testing::FdJacobian(g, y, 3, step)), 1e-5) << y.transpose();
  }
  EXPECT_GT(tested, 200);
}

TEST(TriangleMesh, CheckClosedNamesTheOpenEdge) {
  TriangleMesh cube = Cube(Vec3::Ones());
  EXPECT_EQ(CheckClosed(cube), "");
  cube.faces.pop_back();
  EXPECT_NE(CheckClosed(cube).find("is not closed: edge"), std::string::npos);
  cube.faces.push_back({0, 1, 9});
  EXPECT_NE(CheckClosed(cube).find("refers to vertex 10"), std::string::npos);
  TriangleMesh empty;
  EXPECT_EQ(CheckClosed(empty), "has no faces");
}

/// The nearest triangle by a loop, as an injected search (physics/ injects FCL's BVH).
class LoopSearch : public NearestTriangleSearch {
 public:
  explicit LoopSearch(TriangleMesh mesh) : mesh_(std::move(mesh)) {}
  int NearestFace(const Vec3& y) const override {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < mesh_.faces.size(); ++k) {
      const auto& f = mesh_.faces[k];
      // the squared distance to the triangle's plane-clamped nearest point, via a one-face mesh
      TriangleMesh one;
      one.vertices = {mesh_.vertices[f[0]], mesh_.vertices[f[1]], mesh_.vertices[f[2]]};
      one.faces = {{0, 1, 2}};
      const double d = std::abs(TriangleMeshDistance(one).Query(y).distance);
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(k);
      }
    }
    return best;
  }

 private:
  TriangleMesh mesh_;
};

/// A cube with a dent pushed into its top face: closed and concave.
TriangleMesh DentedCube(const Vec3& h) {
  TriangleMesh m = Cube(h);
  m.faces.erase(m.faces.begin() + 2, m.faces.begin() + 4);  // the top face z = +h
  m.vertices.emplace_back(0.0, 0.0, -0.2 * h.z());
  m.faces.push_back({4, 5, 8});
  m.faces.push_back({5, 7, 8});
  m.faces.push_back({7, 6, 8});
  m.faces.push_back({6, 4, 8});
  return m;
}

TEST(TriangleMesh, InjectedSearchAgreesWithTheReference) {
  const TriangleMesh m = DentedCube(Vec3(0.7, 0.9, 0.6));
  ASSERT_EQ(CheckClosed(m), "");
  const TriangleMeshDistance reference(m);
  const TriangleMeshDistance searched(m, std::make_shared<LoopSearch>(m));
  EXPECT_TRUE(searched.searched());
  EXPECT_EQ(searched.Triangles(), &searched.mesh());
  SplitMix64 rng(21);
  int inside = 0, tested = 0;
  const double step = 1e-5;
  for (int trial = 0; trial < 600; ++trial) {
    const Vec3 y = RandomVec(rng, -1.3, 1.3, 3);
    const DistanceSample a = reference.Query(y), b = searched.Query(y);
    EXPECT_NEAR(a.distance, b.distance, 1e-14) << y.transpose();
    EXPECT_LT((a.gradient - b.gradient).norm(), 1e-12) << y.transpose();
    EXPECT_LT((a.hessian - b.hessian).norm(), 1e-9 * (1.0 + a.hessian.norm())) << y.transpose();
    inside += a.distance < 0.0;
    if (std::abs(a.distance) < 0.02 || trial % 4 != 0) continue;
    ++tested;
    auto f = [&](const Vec3& p) { return searched.Query(p).distance; };
    auto g = [&](const Vec3& p) { return searched.Query(p).gradient; };
    EXPECT_LT(RelErr(b.gradient, testing::FdGradient(f, y, 3, step)), 1e-6) << y.transpose();
    EXPECT_LT(RelErr(b.hessian, testing::FdJacobian(g, y, 3, step)), 1e-5) << y.transpose();
  }
  EXPECT_GT(inside, 50);
  EXPECT_GT(tested, 80);
  // an open mesh cannot be signed by pseudo-normals
  TriangleMesh open = m;
  open.faces.pop_back();
  EXPECT_THROW(TriangleMeshDistance(open, std::make_shared<LoopSearch>(open)),
               std::invalid_argument);
}

}  // namespace
}  // namespace rt
