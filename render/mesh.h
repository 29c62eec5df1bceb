#pragma once
/// The region's surface for the 3D renderer, built on the CPU (no GL here) by marching
/// tetrahedra over its rows.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/region.h"
#include "render/frame.h"

namespace rt {

/// Triangles with per-vertex normals. Indexed when `indices` is non-empty, else every three
/// consecutive vertices form a triangle. Counter-clockwise seen from outside (the normal side).
struct RenderMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;
  std::vector<uint32_t> indices;
  size_t TriangleCount() const {
    return indices.empty() ? positions.size() / 3 : indices.size() / 3;
  }
};

/// The surface max_l f_l(T) = 0 of a 3D region, in T space, by marching tetrahedra on a grid
/// over `t_box` (grown by a margin) with `cells_along_longest` cells along its longest side.
/// Grid nodes on the box's boundary count as outside, so a region that the box cuts (a
/// half-space, an outside row) still gets a closed surface. Indexed; a vertex's normal is the
/// gradient in T space (a covector: world normal = A^T n) of the row shading its triangles, so
/// creases between rows stay sharp; the box cut uses face normals.
RenderMesh TriangulateRegion(const Region& region, const WorldBox& t_box,
                             int cells_along_longest = 64);

/// The surface of a 3D obstacle at its placement, world m, not indexed: a sphere and a capsule
/// with smooth normals (`segments` around, `segments / 4` per half turn of latitude), a box and
/// a mesh with face normals. Empty for the 2D-only polygon.
RenderMesh ObstacleSurface(const FrameObstacle& obstacle, int segments = 32);

}  // namespace rt
