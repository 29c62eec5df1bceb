// Tests for core/obstacle_mesh_check:
//  - convex closed meshes pass: a tetrahedron, a cube, a cube whose faces are split into
//    coplanar triangles, a bipyramid;
//  - a bipyramid with its top apex pushed in below the rim (a dent) is refused, naming a reflex
//    edge and the dihedral angle there;
//  - two disjoint tetrahedra (locally convex at every edge) are refused, naming a vertex outside
//    a triangle's plane.
#include "core/obstacle_mesh_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

namespace rt {
namespace {

TriangleMesh Tetrahedron(const Vec3& offset) {
  TriangleMesh tet;
  tet.vertices = {offset, offset + Vec3::UnitX(), offset + Vec3::UnitY(), offset + Vec3::UnitZ()};
  tet.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return tet;
}

/// Cube [-1, 1]^3 with outward counter-clockwise faces, each square split into two triangles.
TriangleMesh Cube() {
  TriangleMesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back(k & 1 ? 1.0 : -1.0, k & 2 ? 1.0 : -1.0, k & 4 ? 1.0 : -1.0);
  m.faces = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
             {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

/// A bipyramid over a regular hexagon of radius 1 (vertices 1..6), bottom apex at z = -1
/// (vertex 7), top apex at z = top (vertex 8): a dent when top < 0.
TriangleMesh Bipyramid(double top) {
  TriangleMesh m;
  for (int k = 0; k < 6; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 6.0;
    m.vertices.emplace_back(std::cos(a), std::sin(a), 0.0);
  }
  m.vertices.emplace_back(0.0, 0.0, -1.0);
  m.vertices.emplace_back(0.0, 0.0, top);
  for (int k = 0; k < 6; ++k) {
    const int a = k, b = (k + 1) % 6;
    m.faces.push_back({a, b, 7});  // top: counter-clockwise seen from above
    m.faces.push_back({b, a, 6});  // bottom
  }
  return m;
}

TEST(CheckConvex, ConvexMeshesPass) {
  EXPECT_EQ(CheckConvex(Tetrahedron(Vec3::Zero())), "");
  EXPECT_EQ(CheckConvex(Cube()), "");
  EXPECT_EQ(CheckConvex(Bipyramid(1.0)), "");
  EXPECT_EQ(CheckConvex(Bipyramid(1e-3)), "");  // nearly flat on top, still convex
}

TEST(CheckConvex, ADentedBipyramidNamesAReflexEdge) {
  const std::string message = CheckConvex(Bipyramid(-0.4));
  ASSERT_NE(message, "");
  EXPECT_NE(message.find("is not convex: the edge ("), std::string::npos) << message;
  EXPECT_NE(message.find(", 8) between triangles"), std::string::npos) << message;  // to the apex
  EXPECT_NE(message.find("is reflex"), std::string::npos) << message;
  // the bowl's triangles meet at more than 180 degrees inside the solid
  const size_t at = message.find("dihedral angle there is ");
  ASSERT_NE(at, std::string::npos);
  const double angle = std::stod(message.substr(at + 24));
  EXPECT_GT(angle, 180.0);
  EXPECT_LT(angle, 360.0);
}

TEST(CheckConvex, TwoSolidsAreLocallyConvexButNotConvex) {
  TriangleMesh two = Tetrahedron(Vec3::Zero());
  const TriangleMesh other = Tetrahedron(Vec3(3.0, 0.0, 0.0));
  for (const Vec3& p : other.vertices) two.vertices.push_back(p);
  for (auto f : other.faces) two.faces.push_back({f[0] + 4, f[1] + 4, f[2] + 4});
  const std::string message = CheckConvex(two);
  EXPECT_NE(message.find("is not convex: vertex "), std::string::npos) << message;
  EXPECT_NE(message.find("outside the plane of triangle"), std::string::npos) << message;
}

}  // namespace
}  // namespace rt
