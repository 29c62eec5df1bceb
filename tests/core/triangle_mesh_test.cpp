// Tests for core/triangle_mesh:
//  - a cube mesh gives the same signed distance, gradient and Hessian as the analytic box,
//    outside and inside, at random points;
//  - a tetrahedron's gradient and Hessian against central differences; winding numbers;
//  - CheckClosed accepts closed meshes and names the open edge of an open one; it refuses
//    inside-out, inconsistently oriented, flat, degenerate and non-manifold meshes;
//  - with an injected NearestTriangleSearch (here a plain loop standing in for physics/'s FCL
//    BVH) the pseudo-normal sign, distance, gradient and Hessian equal the reference's, and the
//    derivatives match central differences, on a concave mesh.
#include "core/triangle_mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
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

/// `mesh` with every face's order reversed (inside out).
TriangleMesh Reversed(TriangleMesh mesh) {
  for (auto& f : mesh.faces) std::swap(f[1], f[2]);
  return mesh;
}

/// `b`'s vertices and faces appended to `a`'s, its vertices moved by `shift`.
TriangleMesh Union(TriangleMesh a, const TriangleMesh& b, const Vec3& shift) {
  const int offset = static_cast<int>(a.vertices.size());
  for (const Vec3& v : b.vertices) a.vertices.push_back(v + shift);
  for (const auto& f : b.faces) a.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  return a;
}

TEST(TriangleMesh, CheckClosedRefusesWhatTheSignsWouldDisagreeOn) {
  const TriangleMesh cube = Cube(Vec3(0.5, 1.0, 0.7));
  int face = 7;
  EXPECT_EQ(CheckClosed(cube, &face), "");
  EXPECT_EQ(face, -1);
  // two separate cubes: two parts, each a solid
  EXPECT_EQ(CheckClosed(Union(cube, cube, Vec3(3, 0, 0))), "");
  // inside out: the winding number is -1 inside and pseudo-normals say "inside" outside
  EXPECT_NE(CheckClosed(Reversed(cube), &face).find("is inside out"), std::string::npos);
  EXPECT_EQ(face, 0);
  EXPECT_NE(CheckClosed(Union(cube, Reversed(cube), Vec3(3, 0, 0)), &face)
                .find("is inside out (the part with face 13)"),
            std::string::npos);
  EXPECT_EQ(face, 12);
  // one face reversed: its edges run the same way as its neighbours'
  TriangleMesh flipped = cube;
  std::swap(flipped.faces[5][1], flipped.faces[5][2]);
  EXPECT_NE(CheckClosed(flipped).find("is not consistently oriented"), std::string::npos);
  // a two-sided triangle, alone or beside a cube: closed and oriented, but no volume
  TriangleMesh sheet;
  sheet.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  sheet.faces = {{0, 1, 2}, {0, 2, 1}};
  EXPECT_NE(CheckClosed(sheet).find("encloses no volume"), std::string::npos);
  EXPECT_NE(CheckClosed(Union(cube, sheet, Vec3(3, 0, 0)), &face).find("encloses no volume"),
            std::string::npos);
  EXPECT_EQ(face, 12);
  // a flat box (height 1e-6 of its size) is still a solid; a sliver face is not
  EXPECT_EQ(CheckClosed(Cube(Vec3(1.0, 1.0, 1e-6))), "");
  TriangleMesh sliver = cube;
  sliver.vertices.push_back(0.5 * (cube.vertices[0] + cube.vertices[1]));  // on edge (0, 1)
  sliver.faces.push_back({0, 8, 1});
  EXPECT_NE(CheckClosed(sliver, &face).find("face 13 is degenerate"), std::string::npos);
  EXPECT_EQ(face, 12);
  // two cubes sharing a corner: every edge in two faces, but two fans at the corner
  TriangleMesh bowtie = cube;
  const Vec3 corner = cube.vertices[7];
  for (int k = 1; k < 8; ++k)
    bowtie.vertices.push_back(cube.vertices[k] - cube.vertices[0] + corner);
  for (const auto& f : cube.faces) {
    std::array<int, 3> g{};
    for (int k = 0; k < 3; ++k) g[k] = f[k] == 0 ? 7 : f[k] + 7;
    bowtie.faces.push_back(g);
  }
  EXPECT_NE(CheckClosed(bowtie).find("is not manifold at vertex 8"), std::string::npos);
  // a torus (genus 1) is a solid
  TriangleMesh torus;
  const int n = 24, m = 12;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * std::numbers::pi * i / n, v = 2 * std::numbers::pi * j / m;
      torus.vertices.emplace_back((1 + 0.3 * std::cos(v)) * std::cos(u),
                                  (1 + 0.3 * std::cos(v)) * std::sin(u), 0.3 * std::sin(v));
    }
  auto at = [&](int i, int j) { return (i % n) * m + (j % m); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      torus.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      torus.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  EXPECT_EQ(CheckClosed(torus), "");
  EXPECT_NE(CheckClosed(Reversed(torus)).find("is inside out"), std::string::npos);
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
