#pragma once
/// A closed triangle mesh and an exact DistanceQuery on it (docs/obstacles.md).
///
/// The nearest point of a triangle is found by Voronoi regions (face, edge, vertex), so the
/// unsigned distance d, its gradient (y - p) / d and its Hessian (0 on a face, (I - e e^T -
/// g g^T) / d on an edge of direction e, (I - g g^T) / d at a vertex) are exact.
///
/// Two ways to find the nearest triangle and the sign:
///  - the reference (TriangleMeshDistance(mesh)): every triangle, O(faces), and the sign from
///    the generalised winding number (sum of the triangles' solid angles / 4 pi), which is 1
///    inside a closed, consistently oriented mesh and 0 outside;
///  - an injected NearestTriangleSearch (TriangleMeshDistance(mesh, search)): a geometry
///    library's BVH names the nearest triangle (physics/ implements it with FCL, so core/ never
///    includes a geometry library), core finds its nearest feature as above and takes the sign
///    from that feature's angle-weighted pseudo-normal (Baerentzen and Aanaes 2005), exact for
///    a closed, consistently oriented mesh. O(log faces) per query; the distance, gradient and
///    Hessian are computed by the same code as the reference's.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/obstacle.h"
#include "core/types.h"

namespace rt {

struct TriangleMesh {
  std::vector<Vec3> vertices;             ///< m
  std::vector<std::array<int, 3>> faces;  ///< vertex indices, counter-clockwise seen from outside
};

/// Empty when the mesh bounds a solid whose inside every distance query agrees on: every face
/// index in range; no degenerate face (area at most kDegenerateFaceRatio times its longest
/// edge squared); closed (every undirected edge in exactly two faces); consistently oriented
/// (those two faces run the edge in opposite directions); manifold at every vertex (its faces
/// form one fan); and every connected part encloses a positive volume (outward faces; at most
/// kFlatPartRatio times its bounding-box diagonal cubed counts as none: a two-sided sheet).
/// Else a description of the first rule broken; `face` (when given) is set to the 0-based face
/// it concerns, -1 when none. Self-intersection is not checked.
std::string CheckClosed(const TriangleMesh& mesh, int* face = nullptr);

/// |(b - a) x (c - a)| / (longest edge)^2 at or below which a face is degenerate (a sliver
/// whose normal is rounding noise).
constexpr double kDegenerateFaceRatio = 1e-14;
/// Volume / (bounding-box diagonal)^3 of a connected part at or below which it encloses none.
constexpr double kFlatPartRatio = 1e-9;

/// Which triangle of a mesh is nearest to a point: the part of a mesh distance that a BVH
/// does in O(log faces). Implementations must be thread-safe for concurrent const calls and
/// must not allocate.
class NearestTriangleSearch {
 public:
  virtual ~NearestTriangleSearch() = default;
  /// Index into mesh.faces of a triangle nearest to y (shape coordinates, m); any one of them
  /// on a tie. The mesh is the one the search was built on.
  virtual int NearestFace(const Vec3& y) const = 0;
};

/// Angle-weighted pseudo-normals of a closed mesh (unit face normals; per face, the sums of the
/// two adjacent face normals of its edges ab, ac, bc; per vertex, the adjacent face normals
/// weighted by the face's angle there). A point y outside has (y - p) . n >= 0 with p its nearest
/// point and n the pseudo-normal of p's feature (Baerentzen and Aanaes 2005).
struct PseudoNormals {
  std::vector<Vec3> face;
  std::vector<std::array<Vec3, 3>> edge;  ///< per face: ab, ac, bc
  std::vector<Vec3> vertex;
};
PseudoNormals ComputePseudoNormals(const TriangleMesh& mesh);

class TriangleMeshDistance : public DistanceQuery {
 public:
  /// The reference: brute-force nearest triangle, winding-number sign.
  explicit TriangleMeshDistance(TriangleMesh mesh);
  /// Nearest triangle from `search` (built on the same mesh), pseudo-normal sign. The mesh
  /// must pass CheckClosed (the pseudo-normal sign is exact only then); throws
  /// std::invalid_argument otherwise.
  TriangleMeshDistance(TriangleMesh mesh, std::shared_ptr<const NearestTriangleSearch> search);
  DistanceSample Query(const Vec3& y) const override;
  void Bounds(Vec3& lo, Vec3& hi) const override;
  const TriangleMesh* Triangles() const override { return &mesh_; }
  /// Winding number of the mesh around y (1 inside, 0 outside for a closed mesh).
  double WindingNumber(const Vec3& y) const;
  const TriangleMesh& mesh() const { return mesh_; }
  /// True when a NearestTriangleSearch was injected.
  bool searched() const { return search_ != nullptr; }

 private:
  TriangleMesh mesh_;
  Vec3 lo_, hi_;
  std::shared_ptr<const NearestTriangleSearch> search_;  // null: the reference
  PseudoNormals normals_;                                // with a search only
};

}  // namespace rt
