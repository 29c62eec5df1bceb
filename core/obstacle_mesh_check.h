#pragma once
/// Convexity of a closed triangle mesh, required of mesh obstacles (docs/obstacles.md section
/// 1a): outside a convex shape the distance is C1 with a gradient that is Lipschitz (constant
/// 1/d), so the barrier U(d - rho) is C1; above a concavity the nearest face changes across a
/// medial surface that starts at the reflex edge, the gradient flips there and the barrier is not
/// C1.
#include <string>

#include "core/triangle_mesh.h"

namespace rt {

/// Empty when the closed, consistently oriented mesh (CheckClosed empty) bounds a convex solid:
/// no reflex edge (at every edge the vertex opposite in one triangle lies on or below the other
/// triangle's plane) and every vertex on or below every triangle's plane, both within 1e-9 of the
/// mesh's bounding-box diagonal. Otherwise a description of the first reflex edge (its OBJ
/// vertex numbers, its two triangles and the solid's dihedral angle there, above 180 degrees) or
/// of a vertex outside a triangle's plane. Degenerate triangles (zero area) are skipped.
/// O(edges log edges + triangles x vertices).
std::string CheckConvex(const TriangleMesh& mesh);

}  // namespace rt
