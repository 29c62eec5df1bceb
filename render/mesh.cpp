#include "render/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include <Eigen/Geometry>
#include <numbers>

#include "core/triangle_mesh.h"

namespace rt {
namespace {

// Kuhn (Freudenthal) split of a cube into six tetrahedra along its main diagonal 0 -> 7, one
// per order of stepping along x, y, z; corner c = x + 2 y + 4 z. Neighbouring cubes agree on
// their shared faces, so the surface has no cracks.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                             {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

}  // namespace

RenderMesh TriangulateRegion(const Region& region, const WorldBox& t_box, int cells_along_longest) {
  if (region.dim != 3) throw std::invalid_argument("TriangulateRegion: region must be 3D");
  if (t_box.Empty()) throw std::invalid_argument("TriangulateRegion: empty box");
  cells_along_longest = std::max(cells_along_longest, 4);
  const Vec3 extent = (t_box.max - t_box.min).cwiseMax(1e-9);
  const double h = extent.maxCoeff() / cells_along_longest;
  // two cells of margin each side: the boundary nodes are forced outside
  std::array<int, 3> n{};
  Vec3 lo = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    const int cells = std::max(2, static_cast<int>(std::ceil(extent[k] / h)));
    n[k] = cells + 4;  // cells along axis k
    lo[k] = 0.5 * (t_box.min[k] + t_box.max[k]) - 0.5 * n[k] * h;
  }
  const int nx = n[0] + 1, ny = n[1] + 1, nz = n[2] + 1;  // nodes
  auto node = [&](int i, int j, int k) {
    return Vec3(lo + h * Vec3(double(i), double(j), double(k)));
  };
  std::vector<double> value(static_cast<size_t>(nx) * ny * nz);
  auto index = [&](int i, int j, int k) { return (static_cast<size_t>(k) * ny + j) * nx + i; };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double f = MaxRowValue(region, node(i, j, k));
        const bool boundary =
            i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
        if (boundary) f = std::max(f, 0.5 * h);
        // a node exactly on the surface would collapse several cut vertices onto it; nudged
        // outside, they stay distinct and the surface stays closed
        if (std::abs(f) < 1e-9 * h) f = 1e-9 * h;
        value[index(i, j, k)] = f;
      }

  // vertices are shared between triangles: one per (grid edge, row that shades it), so a
  // crease between two rows (or the box cut) keeps a sharp normal on each side
  RenderMesh mesh;
  std::unordered_map<uint64_t, uint32_t> shared;
  const uint64_t row_slots = region.rows.size() + 1;  // + the box cut
  struct Cut {
    uint64_t edge;  // lower node * 8 + offset bits to the upper node
    Vec3 position;
  };
  auto vertex = [&](const Cut& cut, uint64_t row_slot, const Vec3& face) {
    const uint64_t key = cut.edge * row_slots + row_slot;
    const auto found = shared.find(key);
    if (found != shared.end()) return found->second;
    Vec3 normal = face;
    if (row_slot < region.rows.size()) {
      const Vec3 g = EvaluateRow(region.rows[row_slot], cut.position, region.dim).gradient;
      if (g.norm() > 1e-12) normal = g.normalized();
    }
    const uint32_t id = static_cast<uint32_t>(mesh.positions.size());
    mesh.positions.push_back(cut.position.cast<float>());
    mesh.normals.push_back(normal.cast<float>());
    shared.emplace(key, id);
    return id;
  };
  auto emit = [&](const Cut& a, const Cut& b, const Cut& c, const Vec3& inside, const Vec3& outside,
                  bool touches_box) {
    const Cut* q[3] = {&a, &b, &c};
    Vec3 face = (b.position - a.position).cross(c.position - a.position);
    if (face.dot(outside - inside) < 0.0) {
      std::swap(q[1], q[2]);
      face = -face;
    }
    // slivers are kept (they cover no pixel) so that every edge keeps its two triangles
    const double area2 = face.norm();
    face = area2 > 0.0 ? Vec3(face / area2) : Vec3((outside - inside).normalized());
    // the row shading this triangle: the largest at its centroid
    uint64_t slot = region.rows.size();
    if (!touches_box) {
      const Vec3 centroid = (a.position + b.position + c.position) / 3.0;
      double worst = -std::numeric_limits<double>::infinity();
      for (size_t l = 0; l < region.rows.size(); ++l) {
        const double f = RowValue(region.rows[l], centroid, region.dim);
        if (f > worst) {
          worst = f;
          slot = l;
        }
      }
    }
    for (const Cut* cut : q) mesh.indices.push_back(vertex(*cut, slot, face));
  };

  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        std::array<Vec3, 8> p{};
        std::array<double, 8> f{};
        std::array<size_t, 8> id{};
        int inside_corners = 0;
        for (int c = 0; c < 8; ++c) {
          const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
          p[c] = node(i + di, j + dj, k + dk);
          id[c] = index(i + di, j + dj, k + dk);
          f[c] = value[id[c]];
          if (f[c] < 0.0) ++inside_corners;
        }
        if (inside_corners == 0 || inside_corners == 8) continue;
        const bool touches_box =
            i == 0 || j == 0 || k == 0 || i + 2 == nx || j + 2 == ny || k + 2 == nz;
        // the edges of a Kuhn tetrahedron join corners whose bits nest, so the offset from
        // the lower corner to the upper one is a non-negative step; interpolating from the
        // lower one gives every cube the same point for a shared edge
        auto cut = [&](int ca, int cb) {
          const int lower = (ca & cb) == ca ? ca : cb;
          const int upper = lower == ca ? cb : ca;
          const double t = f[lower] / (f[lower] - f[upper]);
          return Cut{static_cast<uint64_t>(id[lower]) * 8 + static_cast<uint64_t>(ca ^ cb),
                     p[lower] + t * (p[upper] - p[lower])};
        };
        for (const auto& tet : kTets) {
          int in[4], out[4], n_in = 0, n_out = 0;
          for (int v : tet) (f[v] < 0.0 ? in[n_in++] : out[n_out++]) = v;
          if (n_in == 0 || n_out == 0) continue;
          if (n_in == 1 || n_out == 1) {
            // one corner on its own side: one triangle on its three edges
            const int lone = n_in == 1 ? in[0] : out[0];
            const int* others = n_in == 1 ? out : in;
            const int a_in = n_in == 1 ? lone : others[0];
            const int a_out = n_in == 1 ? others[0] : lone;
            emit(cut(lone, others[0]), cut(lone, others[1]), cut(lone, others[2]), p[a_in],
                 p[a_out], touches_box);
          } else {
            // two inside (a, b), two outside (c, d): the quad ac, ad, bd, bc
            const int a = in[0], b = in[1], c = out[0], d = out[1];
            const Cut ac = cut(a, c), ad = cut(a, d), bd = cut(b, d), bc = cut(b, c);
            emit(ac, ad, bd, p[a], p[c], touches_box);
            emit(ac, bd, bc, p[a], p[c], touches_box);
          }
        }
      }
  return mesh;
}

namespace {

void AddTriangle(RenderMesh& mesh, const std::array<Vec3, 3>& p, const std::array<Vec3, 3>& n) {
  for (int k = 0; k < 3; ++k) {
    mesh.positions.push_back(p[k].cast<float>());
    mesh.normals.push_back(n[k].cast<float>());
  }
}

/// A capsule of radius r round the segment a-b (a sphere when a == b) in the obstacle's own
/// coordinates: rings of latitude, the lower half round a and the upper half round b, so the
/// cylinder is the band between the two equators.
void AddCapsule(RenderMesh& mesh, const FrameObstacle& o, const Vec3& a, const Vec3& b, double r,
                int segments) {
  const Vec3 axis = b - a;
  const Vec3 e3 = axis.norm() > 0.0 ? Vec3(axis.normalized()) : Vec3(Vec3::UnitZ());
  const Vec3 e1 = e3.unitOrthogonal(), e2 = e3.cross(e1);
  const int around = std::max(segments, 8), quarter = std::max(segments / 4, 2);
  struct Ring {
    double latitude;
    Vec3 centre;
  };
  std::vector<Ring> rings;
  for (int i = 0; i <= quarter; ++i)
    rings.push_back({-0.5 * std::numbers::pi * (1.0 - double(i) / quarter), a});
  for (int i = 0; i <= quarter; ++i) rings.push_back({0.5 * std::numbers::pi * i / quarter, b});
  const auto point = [&](const Ring& ring, int j, Vec3& normal) {
    const double lon = 2.0 * std::numbers::pi * j / around;
    normal = std::cos(ring.latitude) * (std::cos(lon) * e1 + std::sin(lon) * e2) +
             std::sin(ring.latitude) * e3;
    const Vec3 local = ring.centre + r * normal;
    normal = o.rotation * normal;
    return o.ToWorld(local);
  };
  for (size_t i = 0; i + 1 < rings.size(); ++i)
    for (int j = 0; j < around; ++j) {
      Vec3 n00, n01, n10, n11;
      const Vec3 p00 = point(rings[i], j, n00), p01 = point(rings[i], j + 1, n01);
      const Vec3 p10 = point(rings[i + 1], j, n10), p11 = point(rings[i + 1], j + 1, n11);
      AddTriangle(mesh, {p00, p01, p11}, {n00, n01, n11});
      AddTriangle(mesh, {p00, p11, p10}, {n00, n11, n10});
    }
}

}  // namespace

RenderMesh ObstacleSurface(const FrameObstacle& o, int segments) {
  RenderMesh mesh;
  switch (o.shape) {
    case ObstacleShape::kSphere:
      AddCapsule(mesh, o, o.center, o.center, o.radius, segments);
      break;
    case ObstacleShape::kCapsule:
      AddCapsule(mesh, o, o.from, o.to, o.radius, segments);
      break;
    case ObstacleShape::kBox: {
      for (int axis = 0; axis < 3; ++axis)
        for (const double side : {-1.0, 1.0}) {
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          const Vec3 c = o.center + side * o.half_extents[axis] * o.orientation.col(axis);
          const Vec3 du = o.half_extents[u] * o.orientation.col(u);
          const Vec3 dv = o.half_extents[v] * o.orientation.col(v);
          const Vec3 n = o.rotation * (side * o.orientation.col(axis));
          const Vec3 p0 = o.ToWorld(c - du - dv), p1 = o.ToWorld(c + du - dv);
          const Vec3 p2 = o.ToWorld(c + du + dv), p3 = o.ToWorld(c - du + dv);
          AddTriangle(mesh, {p0, p1, p2}, {n, n, n});
          AddTriangle(mesh, {p0, p2, p3}, {n, n, n});
        }
      break;
    }
    case ObstacleShape::kMesh: {
      if (!o.mesh) break;
      const auto& v = o.mesh->vertices;
      for (const auto& f : o.mesh->faces) {
        const Vec3 a = o.ToWorld(v[f[0]]), b = o.ToWorld(v[f[1]]), c = o.ToWorld(v[f[2]]);
        const Vec3 n = (b - a).cross(c - a).normalized();
        AddTriangle(mesh, {a, b, c}, {n, n, n});
      }
      break;
    }
    case ObstacleShape::kPolygon:
      break;
  }
  return mesh;
}

}  // namespace rt
