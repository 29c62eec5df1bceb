#include "render/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

namespace rt {
namespace {

double Area(const RenderMesh& mesh) {
  double area = 0.0;
  for (size_t t = 0; t < mesh.indices.size(); t += 3) {
    const Eigen::Vector3f& a = mesh.positions[mesh.indices[t]];
    const Eigen::Vector3f& b = mesh.positions[mesh.indices[t + 1]];
    const Eigen::Vector3f& c = mesh.positions[mesh.indices[t + 2]];
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

/// True when every edge is used by exactly two triangles, once in each direction.
bool ClosedAndConsistent(const RenderMesh& mesh) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (size_t t = 0; t < mesh.indices.size(); t += 3)
    for (int e = 0; e < 3; ++e) ++directed[{mesh.indices[t + e], mesh.indices[t + (e + 1) % 3]}];
  for (const auto& [edge, count] : directed) {
    if (count != 1) return false;
    const auto back = directed.find({edge.second, edge.first});
    if (back == directed.end() || back->second != 1) return false;
  }
  return true;
}

/// Closed with consistent winding when vertices are compared by position (vertices split
/// along a crease share a position): every edge is walked as often forwards as backwards.
bool ClosedByPosition(const RenderMesh& mesh) {
  using Key = std::array<float, 3>;
  std::map<std::pair<Key, Key>, int> balance;
  for (size_t t = 0; t < mesh.indices.size(); t += 3)
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3f& p = mesh.positions[mesh.indices[t + e]];
      const Eigen::Vector3f& q = mesh.positions[mesh.indices[t + (e + 1) % 3]];
      const Key a{p.x(), p.y(), p.z()}, b{q.x(), q.y(), q.z()};
      if (a == b) continue;
      if (a < b)
        ++balance[{a, b}];
      else
        --balance[{b, a}];
    }
  for (const auto& entry : balance)
    if (entry.second != 0) return false;
  return true;
}

/// Every triangle's face normal points along its vertices' normals (outward), slivers aside.
bool FacesOutward(const RenderMesh& mesh) {
  for (size_t t = 0; t < mesh.indices.size(); t += 3) {
    const Eigen::Vector3f& a = mesh.positions[mesh.indices[t]];
    const Eigen::Vector3f& b = mesh.positions[mesh.indices[t + 1]];
    const Eigen::Vector3f& c = mesh.positions[mesh.indices[t + 2]];
    const Eigen::Vector3f n = mesh.normals[mesh.indices[t]] + mesh.normals[mesh.indices[t + 1]] +
                              mesh.normals[mesh.indices[t + 2]];
    const Eigen::Vector3f face = (b - a).cross(c - a);
    if (face.norm() < 1e-7f) continue;  // a sliver (kept so that the surface stays closed)
    if (face.dot(n) <= 0.0f) return false;
  }
  return true;
}

TEST(TriangulateRegion, SphereIsClosedRoundAndOutward) {
  Region sphere{3, {MakeEllipsoid(Vec3(1, 0, 0), Vec3(1, 1, 1))}};
  const RenderMesh mesh = TriangulateRegion(sphere, RegionTBox(sphere), 40);
  ASSERT_GT(mesh.TriangleCount(), 1000u);
  const double h = 2.0 / 40;
  for (const auto& p : mesh.positions)
    EXPECT_NEAR((p.cast<double>() - Vec3(1, 0, 0)).norm(), 1.0, 0.5 * h);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3 radial = (mesh.positions[i].cast<double>() - Vec3(1, 0, 0)).normalized();
    EXPECT_GT(mesh.normals[i].cast<double>().dot(radial), 0.99);
  }
  EXPECT_NEAR(Area(mesh), 4.0 * std::numbers::pi, 0.03 * 4.0 * std::numbers::pi);
  EXPECT_TRUE(ClosedAndConsistent(mesh));
  EXPECT_TRUE(ClosedByPosition(mesh));
  EXPECT_TRUE(FacesOutward(mesh));
}

TEST(TriangulateRegion, HalfSpaceCutsWithASharpFlatFace) {
  Region cut{3,
             {MakeEllipsoid(Vec3::Zero(), Vec3(1, 1, 1)),
              MakeHalfSpace(Vec3::Zero(), Vec3::UnitZ(), 0.5)}};
  const RenderMesh mesh = TriangulateRegion(cut, RegionTBox(cut), 40);
  int flat = 0;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    EXPECT_LE(mesh.positions[i].z(), 0.5 + 1e-5);
    // the flat face's normal, on vertices at most about a cell below the cut (triangles
    // straddle the crease)
    if (mesh.normals[i].z() > 0.9999f) {
      ++flat;
      EXPECT_NEAR(mesh.positions[i].z(), 0.5, 1.5 * 2.0 / 40);
    }
  }
  EXPECT_GT(flat, 50);
  EXPECT_TRUE(FacesOutward(mesh));
  // vertices are split along the crease (one normal per side) but the surface is closed
  EXPECT_FALSE(ClosedAndConsistent(mesh));
  EXPECT_TRUE(ClosedByPosition(mesh));
}

TEST(TriangulateRegion, UnboundedRegionIsClosedByTheBox) {
  Region half{3, {MakeHalfSpace(Vec3::Zero(), Vec3::UnitX(), 0.0)}};
  WorldBox box;
  box.Extend(Vec3(-1, -1, -1));
  box.Extend(Vec3(1, 1, 1));
  const RenderMesh mesh = TriangulateRegion(half, box, 20);
  ASSERT_GT(mesh.TriangleCount(), 0u);
  for (const auto& p : mesh.positions) {
    EXPECT_LE(p.x(), 1e-5);
    EXPECT_LE(p.cwiseAbs().maxCoeff(), 1.0 + 3.0 * 2.0 / 20);
  }
  EXPECT_TRUE(ClosedByPosition(mesh));
  EXPECT_TRUE(FacesOutward(mesh));
}

TEST(TriangulateRegion, RejectsTwoDimensionalRegions) {
  Region flat{2, {MakeEllipsoid(Vec3::Zero(), Vec3::Ones())}};
  EXPECT_THROW(TriangulateRegion(flat, RegionTBox(flat)), std::invalid_argument);
  Region sphere{3, {MakeEllipsoid(Vec3::Zero(), Vec3::Ones())}};
  EXPECT_THROW(TriangulateRegion(sphere, WorldBox{}), std::invalid_argument);
}

TEST(ObstacleSurface, ShapesLieOnTheirSurfaceWithOutwardNormals) {
  FrameObstacle sphere;
  sphere.shape = ObstacleShape::kSphere;
  sphere.center = Vec3(0.5, 0.0, 0.0);
  sphere.radius = 0.7;
  sphere.rotation = AxisAngleRotation(Vec3::UnitZ(), 0.5 * std::numbers::pi);
  sphere.origin = Vec3(1.0, 2.0, 3.0);
  const Vec3 centre(1.0, 2.5, 3.0);
  const RenderMesh s = ObstacleSurface(sphere, 24);
  ASSERT_GT(s.TriangleCount(), 100u);
  for (size_t k = 0; k < s.positions.size(); ++k) {
    const Vec3 p = s.positions[k].cast<double>(), n = s.normals[k].cast<double>();
    EXPECT_NEAR((p - centre).norm(), 0.7, 1e-5);
    EXPECT_GT(n.dot(p - centre), 0.69);
  }
  FrameObstacle capsule;
  capsule.shape = ObstacleShape::kCapsule;
  capsule.from = Vec3(0, 0, 0);
  capsule.to = Vec3(0, 0, 2);
  capsule.radius = 0.2;
  for (const Eigen::Vector3f& q : ObstacleSurface(capsule).positions) {
    const Vec3 p = q.cast<double>();
    EXPECT_NEAR((p - Vec3(0, 0, std::clamp(p.z(), 0.0, 2.0))).norm(), 0.2, 1e-5);
  }
  FrameObstacle box;
  box.shape = ObstacleShape::kBox;
  box.half_extents = Vec3(1.0, 0.5, 0.25);
  const RenderMesh b = ObstacleSurface(box);
  EXPECT_EQ(b.TriangleCount(), 12u);
  for (size_t k = 0; k < b.positions.size(); ++k) {
    const Vec3 p = b.positions[k].cast<double>(), n = b.normals[k].cast<double>();
    EXPECT_NEAR(p.cwiseAbs().cwiseQuotient(box.half_extents).maxCoeff(), 1.0, 1e-6);
    EXPECT_NEAR(n.dot(p.cwiseQuotient(box.half_extents)), 1.0, 1e-6);  // on the face it shades
  }
  FrameObstacle polygon;
  polygon.shape = ObstacleShape::kPolygon;
  EXPECT_EQ(ObstacleSurface(polygon).TriangleCount(), 0u);
}

}  // namespace
}  // namespace rt
