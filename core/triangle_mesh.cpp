#include "core/triangle_mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

namespace rt {
namespace {

enum class Feature { kVertex, kEdge, kFace };

struct Closest {
  Vec3 point;
  Feature feature = Feature::kFace;
  Vec3 edge = Vec3::Zero();  ///< unit edge direction when feature == kEdge
  int index = 0;             ///< vertex 0..2 (a, b, c) or edge 0..2 (ab, ac, bc)
};

/// Nearest point of triangle abc to p by Voronoi regions (Ericson, Real-Time Collision
/// Detection, 5.1.5).
Closest ClosestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, Feature::kVertex, Vec3::Zero(), 0};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, Feature::kVertex, Vec3::Zero(), 1};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
    return {a + (d1 / (d1 - d3)) * ab, Feature::kEdge, ab.normalized(), 0};
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, Feature::kVertex, Vec3::Zero(), 2};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
    return {a + (d2 / (d2 - d6)) * ac, Feature::kEdge, ac.normalized(), 1};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), Feature::kEdge,
            (c - b).normalized(), 2};
  const double denom = 1.0 / (va + vb + vc);
  return {a + ab * (vb * denom) + ac * (vc * denom), Feature::kFace, Vec3::Zero(), 0};
}

/// Unsigned distance, gradient and Hessian from y to its nearest point `c` of a triangle.
DistanceSample FromClosest(const Vec3& y, const Closest& c) {
  DistanceSample s;
  const Vec3 u = y - c.point;
  const double d = u.norm();
  s.distance = d;
  s.gradient = u / d;
  const Mat3 gg = s.gradient * s.gradient.transpose();
  switch (c.feature) {
    case Feature::kVertex:
      s.hessian = (Mat3::Identity() - gg) / d;
      break;
    case Feature::kEdge:
      s.hessian = (Mat3::Identity() - c.edge * c.edge.transpose() - gg) / d;
      break;
    case Feature::kFace:
      s.hessian.setZero();
      break;
  }
  return s;
}

void Negate(DistanceSample& s) {
  s.distance = -s.distance;
  s.gradient = -s.gradient;
  s.hessian = -s.hessian;
}

/// Three significant digits ("-0.524").
std::string Short(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

}  // namespace

std::string CheckClosed(const TriangleMesh& mesh, int* face_out) {
  int ignored = -1;
  int& face_at = face_out ? *face_out : ignored;
  face_at = -1;
  auto at = [&](size_t f, std::string message) {
    face_at = static_cast<int>(f);
    return message;
  };
  auto name = [](size_t f) { return "face " + std::to_string(f + 1); };
  auto vertex = [](int v) { return std::to_string(v + 1); };
  const auto& faces = mesh.faces;
  const auto& vertices = mesh.vertices;
  const int nv = static_cast<int>(vertices.size());
  if (faces.empty()) return "has no faces";
  for (size_t f = 0; f < faces.size(); ++f) {
    const auto& face = faces[f];
    for (int k = 0; k < 3; ++k)
      if (face[k] < 0 || face[k] >= nv)
        return at(f,
                  name(f) + " refers to vertex " + vertex(face[k]) + " of " + std::to_string(nv));
    const Vec3 &a = vertices[face[0]], &b = vertices[face[1]], &c = vertices[face[2]];
    const double longest =
        std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    if (!((b - a).cross(c - a).norm() > kDegenerateFaceRatio * longest))
      return at(f, name(f) + " is degenerate (zero area)");
  }

  // every directed edge, sorted so that the two uses of an undirected edge are adjacent
  struct Use {
    int lo, hi;    // the undirected edge
    bool forward;  // run from lo to hi
    int face;
  };
  std::vector<Use> uses;
  uses.reserve(3 * faces.size());
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int u = faces[f][k], v = faces[f][(k + 1) % 3];
      uses.push_back({std::min(u, v), std::max(u, v), u < v, static_cast<int>(f)});
    }
  std::sort(uses.begin(), uses.end(), [](const Use& x, const Use& y) {
    return std::tie(x.lo, x.hi, x.forward, x.face) < std::tie(y.lo, y.hi, y.forward, y.face);
  });
  // connected parts: faces joined by their shared edges (union-find)
  std::vector<int> parent(faces.size());
  for (size_t f = 0; f < faces.size(); ++f) parent[f] = static_cast<int>(f);
  auto root = [&](int f) {
    while (parent[f] != f) f = parent[f] = parent[parent[f]];
    return f;
  };
  for (size_t begin = 0; begin < uses.size();) {
    size_t end = begin + 1;
    while (end < uses.size() && uses[end].lo == uses[begin].lo && uses[end].hi == uses[begin].hi)
      ++end;
    const Use& e = uses[begin];
    const std::string edge = "edge (" + vertex(e.lo) + ", " + vertex(e.hi) + ")";
    const size_t count = end - begin;
    if (count != 2)
      return at(static_cast<size_t>(e.face), "is not closed: " + edge + " belongs to " +
                                                 std::to_string(count) +
                                                 (count == 1 ? " face" : " faces") +
                                                 " (every edge must be shared by two faces)");
    if (uses[begin].forward == uses[begin + 1].forward)
      return at(static_cast<size_t>(uses[begin + 1].face),
                "is not consistently oriented: " + name(static_cast<size_t>(e.face)) + " and " +
                    name(static_cast<size_t>(uses[begin + 1].face)) + " both run " + edge +
                    " the same way (every face counter-clockwise seen from outside)");
    parent[root(uses[begin].face)] = root(uses[begin + 1].face);
    begin = end;
  }

  // manifold vertices: around a vertex v, each face (v, b, c) is a link edge b -> c; with the
  // edges above these form cycles, and the faces are one fan when they form exactly one
  struct Link {
    int v, from, to, face;
  };
  std::vector<Link> links;
  links.reserve(3 * faces.size());
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      links.push_back(
          {faces[f][k], faces[f][(k + 1) % 3], faces[f][(k + 2) % 3], static_cast<int>(f)});
  std::sort(links.begin(), links.end(), [](const Link& x, const Link& y) {
    return std::tie(x.v, x.from) < std::tie(y.v, y.from);
  });
  for (size_t begin = 0; begin < links.size();) {
    size_t end = begin + 1;
    while (end < links.size() && links[end].v == links[begin].v) ++end;
    // follow the cycle through the first link; a fan visits every link of the vertex
    size_t visited = 0;
    int from = links[begin].from;
    do {
      const auto next = std::lower_bound(links.begin() + static_cast<std::ptrdiff_t>(begin),
                                         links.begin() + static_cast<std::ptrdiff_t>(end), from,
                                         [](const Link& l, int value) { return l.from < value; });
      if (next == links.begin() + static_cast<std::ptrdiff_t>(end) || next->from != from) break;
      from = next->to;
      ++visited;
    } while (from != links[begin].from && visited <= end - begin);
    if (visited != end - begin)
      return at(static_cast<size_t>(links[begin].face),
                "is not manifold at vertex " + vertex(links[begin].v) +
                    ": its faces form more than one fan (parts may share edges, not vertices)");
    begin = end;
  }

  // every connected part encloses a positive volume: sum of the tetrahedra (p0, a, b, c) / 6
  struct Part {
    double volume = 0.0;
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 hi = -Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 origin;
    int first_face = -1;
  };
  std::map<int, Part> parts;
  for (size_t f = 0; f < faces.size(); ++f) {
    Part& part = parts[root(static_cast<int>(f))];
    const Vec3 &a = vertices[faces[f][0]], &b = vertices[faces[f][1]], &c = vertices[faces[f][2]];
    if (part.first_face < 0) {
      part.first_face = static_cast<int>(f);
      part.origin = a;
    }
    part.volume += (a - part.origin).dot((b - part.origin).cross(c - part.origin)) / 6.0;
    for (const Vec3* p : {&a, &b, &c}) {
      part.lo = part.lo.cwiseMin(*p);
      part.hi = part.hi.cwiseMax(*p);
    }
  }
  for (const auto& [root_face, part] : parts) {
    const double scale = std::pow((part.hi - part.lo).norm(), 3);
    const std::string which =
        parts.size() == 1 ? ""
                          : " (the part with " + name(static_cast<size_t>(part.first_face)) + ")";
    if (part.volume < -kFlatPartRatio * scale)
      return at(static_cast<size_t>(part.first_face),
                "is inside out" + which + ": its faces are clockwise seen from outside (volume " +
                    Short(part.volume) + " m^3); reverse the order of every face's vertices");
    if (!(part.volume > kFlatPartRatio * scale))
      return at(static_cast<size_t>(part.first_face),
                "encloses no volume" + which +
                    ": a two-sided or flat sheet of faces is not a solid obstacle");
  }
  return "";
}

PseudoNormals ComputePseudoNormals(const TriangleMesh& mesh) {
  const auto& v = mesh.vertices;
  const auto& f = mesh.faces;
  PseudoNormals out;
  out.face.resize(f.size());
  out.vertex.assign(v.size(), Vec3::Zero());
  std::map<std::pair<int, int>, Vec3> edge_sum;
  for (size_t k = 0; k < f.size(); ++k) {
    const Vec3 &a = v[f[k][0]], &b = v[f[k][1]], &c = v[f[k][2]];
    const Vec3 n = (b - a).cross(c - a).normalized();
    out.face[k] = n;
    for (int corner = 0; corner < 3; ++corner) {
      const Vec3& p = v[f[k][corner]];
      const Vec3 e1 = (v[f[k][(corner + 1) % 3]] - p).normalized();
      const Vec3 e2 = (v[f[k][(corner + 2) % 3]] - p).normalized();
      out.vertex[f[k][corner]] += std::acos(std::clamp(e1.dot(e2), -1.0, 1.0)) * n;
      const int i = f[k][corner], j = f[k][(corner + 1) % 3];
      // (try_emplace: a default Eigen vector is uninitialised)
      edge_sum.try_emplace({std::min(i, j), std::max(i, j)}, Vec3::Zero()).first->second += n;
    }
  }
  out.edge.resize(f.size());
  for (size_t k = 0; k < f.size(); ++k) {
    const int ends[3][2] = {{f[k][0], f[k][1]}, {f[k][0], f[k][2]}, {f[k][1], f[k][2]}};
    for (int e = 0; e < 3; ++e)
      out.edge[k][e] =
          edge_sum.at({std::min(ends[e][0], ends[e][1]), std::max(ends[e][0], ends[e][1])});
  }
  return out;
}

TriangleMeshDistance::TriangleMeshDistance(TriangleMesh mesh,
                                           std::shared_ptr<const NearestTriangleSearch> search)
    : TriangleMeshDistance(std::move(mesh)) {
  if (!search) throw std::invalid_argument("TriangleMeshDistance: the search is null");
  const std::string closed = CheckClosed(mesh_);
  if (!closed.empty()) throw std::invalid_argument("TriangleMeshDistance: mesh " + closed);
  search_ = std::move(search);
  normals_ = ComputePseudoNormals(mesh_);
}

TriangleMeshDistance::TriangleMeshDistance(TriangleMesh mesh) : mesh_(std::move(mesh)) {
  lo_ = Vec3::Constant(std::numeric_limits<double>::infinity());
  hi_ = -lo_;
  for (const Vec3& v : mesh_.vertices) {
    lo_ = lo_.cwiseMin(v);
    hi_ = hi_.cwiseMax(v);
  }
}

void TriangleMeshDistance::Bounds(Vec3& lo, Vec3& hi) const {
  lo = lo_;
  hi = hi_;
}

double TriangleMeshDistance::WindingNumber(const Vec3& y) const {
  // solid angle of each triangle seen from y (Van Oosterom and Strackee 1983)
  double total = 0.0;
  for (const auto& f : mesh_.faces) {
    const Vec3 a = mesh_.vertices[f[0]] - y, b = mesh_.vertices[f[1]] - y,
               c = mesh_.vertices[f[2]] - y;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double numerator = a.dot(b.cross(c));
    const double denominator = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    total += 2.0 * std::atan2(numerator, denominator);
  }
  return total / (4.0 * std::numbers::pi);
}

DistanceSample TriangleMeshDistance::Query(const Vec3& y) const {
  if (search_) {
    // the injected search names the triangle; its feature, derivatives and sign are core's
    const int k = search_->NearestFace(y);
    const auto& f = mesh_.faces[k];
    const Closest c =
        ClosestOnTriangle(y, mesh_.vertices[f[0]], mesh_.vertices[f[1]], mesh_.vertices[f[2]]);
    DistanceSample s = FromClosest(y, c);
    const Vec3& pseudo_normal = c.feature == Feature::kFace   ? normals_.face[k]
                                : c.feature == Feature::kEdge ? normals_.edge[k][c.index]
                                                              : normals_.vertex[f[c.index]];
    if ((y - c.point).dot(pseudo_normal) < 0.0) Negate(s);  // inside: -d
    return s;
  }
  double best = std::numeric_limits<double>::infinity();
  Closest nearest;
  for (const auto& f : mesh_.faces) {
    const Closest c =
        ClosestOnTriangle(y, mesh_.vertices[f[0]], mesh_.vertices[f[1]], mesh_.vertices[f[2]]);
    const double d = (y - c.point).squaredNorm();
    if (d < best) {
      best = d;
      nearest = c;
    }
  }
  DistanceSample s = FromClosest(y, nearest);
  // inside a closed mesh the signed distance is -d
  if (WindingNumber(y) > 0.5) Negate(s);
  return s;
}

}  // namespace rt
