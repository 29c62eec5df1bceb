#include "core/obstacle_mesh_check.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

namespace rt {
namespace {

std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

std::string Scientific(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.3g", value);
  return buffer;
}

}  // namespace

std::string CheckConvex(const TriangleMesh& mesh) {
  const auto& v = mesh.vertices;
  if (v.empty() || mesh.faces.empty()) return "";
  Vec3 lo = v.front(), hi = v.front();
  for (const Vec3& p : v) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double tolerance = 1e-9 * (hi - lo).norm();

  // unit outward normals (zero for a degenerate triangle)
  std::vector<Vec3> normal(mesh.faces.size(), Vec3::Zero());
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const Vec3 n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
    if (n.norm() > 0.0) normal[f] = n.normalized();
  }

  // every edge: its two triangles and the vertex opposite in each
  struct Side {
    int face = -1, opposite = -1;
  };
  std::map<std::pair<int, int>, std::vector<Side>> edges;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back({static_cast<int>(f), t[(k + 2) % 3]});
    }
  }
  for (const auto& [edge, sides] : edges) {
    if (sides.size() != 2) continue;  // not closed: CheckClosed names it
    const Vec3& n1 = normal[sides[0].face];
    const Vec3& n2 = normal[sides[1].face];
    if (n1.isZero() || n2.isZero()) continue;
    const Vec3& a = v[edge.first];
    const double above =
        std::max(n1.dot(v[sides[1].opposite] - a), n2.dot(v[sides[0].opposite] - a));
    if (above > tolerance) {
      const double between = std::acos(std::clamp(n1.dot(n2), -1.0, 1.0));
      return "is not convex: the edge (" + std::to_string(edge.first + 1) + ", " +
             std::to_string(edge.second + 1) + ") between triangles " +
             std::to_string(sides[0].face + 1) + " and " + std::to_string(sides[1].face + 1) +
             " is reflex (the solid's dihedral angle there is " +
             Fixed(180.0 + between * 180.0 / std::numbers::pi, 1) +
             " degrees; a vertex of one triangle lies " + Scientific(above) +
             " m above the other's plane)";
    }
  }

  // locally convex everywhere; globally: every vertex below every triangle's plane (a mesh of
  // two solids, or one that winds around twice, is locally convex but not convex)
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    if (normal[f].isZero()) continue;
    const Vec3& a = v[mesh.faces[f][0]];
    for (size_t k = 0; k < v.size(); ++k) {
      const double above = normal[f].dot(v[k] - a);
      if (above > tolerance)
        return "is not convex: vertex " + std::to_string(k + 1) + " lies " + Scientific(above) +
               " m outside the plane of triangle " + std::to_string(f + 1);
    }
  }
  return "";
}

}  // namespace rt
