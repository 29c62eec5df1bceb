#pragma once
/// A closed triangle mesh and an exact, brute-force DistanceQuery on it (docs/obstacles.md).
///
/// The nearest point of every triangle is found by Voronoi regions (face, edge, vertex), so the
/// unsigned distance d, its gradient (y - p) / d and its Hessian (0 on a face, (I - e e^T -
/// g g^T) / d on an edge of direction e, (I - g g^T) / d at a vertex) are exact. The sign comes
/// from the generalised winding number (sum of the triangles' solid angles / 4 pi), which is 1
/// inside a closed, consistently oriented mesh and 0 outside. O(faces) per query: the
/// broadphase only queries robots near the mesh, and physics/ may inject FCL's BVH instead.
#include <array>
#include <string>
#include <vector>

#include "core/obstacle.h"
#include "core/types.h"

namespace rt {

struct TriangleMesh {
  std::vector<Vec3> vertices;             ///< m
  std::vector<std::array<int, 3>> faces;  ///< vertex indices, counter-clockwise seen from outside
};

/// Empty when every undirected edge belongs to exactly two faces, else a description of the
/// first edge that does not (and of any face index out of range or degenerate).
std::string CheckClosed(const TriangleMesh& mesh);

class TriangleMeshDistance : public DistanceQuery {
 public:
  explicit TriangleMeshDistance(TriangleMesh mesh);
  DistanceSample Query(const Vec3& y) const override;
  void Bounds(Vec3& lo, Vec3& hi) const override;
  /// Winding number of the mesh around y (1 inside, 0 outside for a closed mesh).
  double WindingNumber(const Vec3& y) const;
  const TriangleMesh& mesh() const { return mesh_; }

 private:
  TriangleMesh mesh_;
  Vec3 lo_, hi_;
};

}  // namespace rt
