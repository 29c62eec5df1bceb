#include "physics/obstacle_monitor.h"

// The one file of the obstacle check that includes FCL.
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace rt {
namespace {

using Object = fcl::CollisionObject<double>;
using Transform = fcl::Transform3<double>;
using Mesh = fcl::BVHModel<fcl::OBBRSS<double>>;

// Robots' broadphase spheres are inflated by the margin times this factor, so that rounding in
// the AABB bounds can never drop a pair whose clearance is below the margin.
constexpr double kInflationSlack = 1.0 + 1e-6;
// Half height (m) of the prisms and boxes that stand for 2D shapes; any value > 0 gives the
// in-plane distance of a sphere centred at z = 0.
constexpr double kHalfHeight2d = 1.0;

// User data of the broadphase objects: robots i >= 0, obstacles -(k + 1).
void* Tag(std::intptr_t value) { return reinterpret_cast<void*>(value); }
std::intptr_t TagOf(const Object* object) {
  return reinterpret_cast<std::intptr_t>(object->getUserData());
}

enum class Feature { kVertex, kEdge, kFace };

struct Closest {
  Vec3 point;
  Feature feature = Feature::kFace;
  int index = 0;  ///< vertex 0..2 (a, b, c) or edge 0..2 (ab, ac, bc)
};

// Nearest point of triangle abc to p by Voronoi regions (Ericson, Real-Time Collision
// Detection, 5.1.5), the same case analysis as core/triangle_mesh.cpp, with the feature index.
Closest ClosestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, Feature::kVertex, 0};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, Feature::kVertex, 1};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return {a + (d1 / (d1 - d3)) * ab, Feature::kEdge, 0};
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, Feature::kVertex, 2};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return {a + (d2 / (d2 - d6)) * ac, Feature::kEdge, 1};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), Feature::kEdge, 2};
  const double denom = 1.0 / (va + vb + vc);
  return {a + ab * (vb * denom) + ac * (vc * denom), Feature::kFace, 0};
}

// Rotation taking z to the unit vector u.
Mat3 RotationZTo(const Vec3& u) {
  return Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), u).toRotationMatrix();
}

Transform MakeTransform(const Mat3& rotation, const Vec3& translation) {
  Transform t = Transform::Identity();
  t.linear() = rotation;
  t.translation() = translation;
  return t;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FclMeshDistance

struct FclMeshDistance::Impl {
  TriangleMesh mesh;
  std::shared_ptr<Mesh> bvh;
  std::unique_ptr<Object> object;  // the mesh at identity, shared by all (const) queries
  std::shared_ptr<fcl::Sphere<double>> point;    // radius-0 probe
  std::vector<Vec3> face_normal;                 // unit
  std::vector<std::array<Vec3, 3>> edge_normal;  // per face: ab, ac, bc (sum of the 2 faces)
  std::vector<Vec3> vertex_normal;               // angle-weighted
  std::vector<std::array<Vec3, 3>> edge_unit;    // per face: ab, ac, bc directions
  Vec3 lo, hi;
};

FclMeshDistance::FclMeshDistance(TriangleMesh mesh) : impl_(std::make_unique<Impl>()) {
  const std::string closed = CheckClosed(mesh);
  if (!closed.empty()) throw std::invalid_argument("FclMeshDistance: mesh " + closed);
  Impl& m = *impl_;
  m.mesh = std::move(mesh);
  const auto& v = m.mesh.vertices;
  const auto& f = m.mesh.faces;

  // pseudo-normals: faces, edges (sum of the two adjacent face normals), vertices (sum of the
  // adjacent face normals weighted by the face's angle at the vertex)
  m.face_normal.resize(f.size());
  m.vertex_normal.assign(v.size(), Vec3::Zero());
  std::map<std::pair<int, int>, Vec3> edge_sum;
  for (size_t k = 0; k < f.size(); ++k) {
    const Vec3 &a = v[f[k][0]], &b = v[f[k][1]], &c = v[f[k][2]];
    const Vec3 n = (b - a).cross(c - a).normalized();
    m.face_normal[k] = n;
    for (int corner = 0; corner < 3; ++corner) {
      const Vec3& p = v[f[k][corner]];
      const Vec3 e1 = (v[f[k][(corner + 1) % 3]] - p).normalized();
      const Vec3 e2 = (v[f[k][(corner + 2) % 3]] - p).normalized();
      m.vertex_normal[f[k][corner]] += std::acos(std::clamp(e1.dot(e2), -1.0, 1.0)) * n;
      const int i = f[k][corner], j = f[k][(corner + 1) % 3];
      // (try_emplace: a default Eigen vector is uninitialised)
      edge_sum.try_emplace({std::min(i, j), std::max(i, j)}, Vec3::Zero()).first->second += n;
    }
  }
  m.edge_normal.resize(f.size());
  m.edge_unit.resize(f.size());
  for (size_t k = 0; k < f.size(); ++k) {
    const int ends[3][2] = {{f[k][0], f[k][1]}, {f[k][0], f[k][2]}, {f[k][1], f[k][2]}};
    for (int e = 0; e < 3; ++e) {
      const int i = ends[e][0], j = ends[e][1];
      m.edge_normal[k][e] = edge_sum.at({std::min(i, j), std::max(i, j)});
      m.edge_unit[k][e] = (v[j] - v[i]).normalized();
    }
  }

  // BVH of the triangles
  std::vector<fcl::Vector3<double>> points(v.begin(), v.end());
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(f.size());
  for (const auto& face : f) triangles.emplace_back(face[0], face[1], face[2]);
  m.bvh = std::make_shared<Mesh>();
  m.bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(points.size()));
  m.bvh->addSubModel(points, triangles);
  m.bvh->endModel();
  m.bvh->computeLocalAABB();
  m.object = std::make_unique<Object>(m.bvh, Transform::Identity());
  m.point = std::make_shared<fcl::Sphere<double>>(0.0);

  m.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  m.hi = -m.lo;
  for (const Vec3& p : v) {
    m.lo = m.lo.cwiseMin(p);
    m.hi = m.hi.cwiseMax(p);
  }
}

FclMeshDistance::~FclMeshDistance() = default;

const TriangleMesh& FclMeshDistance::mesh() const { return impl_->mesh; }

void FclMeshDistance::Bounds(Vec3& lo, Vec3& hi) const {
  lo = impl_->lo;
  hi = impl_->hi;
}

DistanceSample FclMeshDistance::Query(const Vec3& y) const {
  const Impl& m = *impl_;
  // nearest triangle from FCL's BVH traversal (b1: primitive of the mesh, the first object)
  const Object probe(m.point, MakeTransform(Mat3::Identity(), y));
  fcl::DistanceRequest<double> request;
  fcl::DistanceResult<double> result;
  fcl::distance(m.object.get(), &probe, request, result);
  const int k = static_cast<int>(result.b1);
  if (k < 0 || k >= static_cast<int>(m.mesh.faces.size())) {
    std::fprintf(stderr, "regiontrack: FclMeshDistance: FCL returned no triangle\n");
    std::abort();
  }

  // exact nearest feature of that triangle
  const auto& face = m.mesh.faces[k];
  const auto& v = m.mesh.vertices;
  const Closest c = ClosestOnTriangle(y, v[face[0]], v[face[1]], v[face[2]]);
  DistanceSample s;
  const Vec3 u = y - c.point;
  const double d = u.norm();
  s.distance = d;
  s.gradient = u / d;
  const Mat3 gg = s.gradient * s.gradient.transpose();
  Vec3 pseudo_normal = Vec3::Zero();
  switch (c.feature) {
    case Feature::kVertex:
      s.hessian = (Mat3::Identity() - gg) / d;
      pseudo_normal = m.vertex_normal[face[c.index]];
      break;
    case Feature::kEdge: {
      const Vec3& e = m.edge_unit[k][c.index];
      s.hessian = (Mat3::Identity() - e * e.transpose() - gg) / d;
      pseudo_normal = m.edge_normal[k][c.index];
      break;
    }
    case Feature::kFace:
      s.hessian.setZero();
      pseudo_normal = m.face_normal[k];
      break;
  }
  // inside (u against the pseudo-normal): the signed distance is -d
  if (u.dot(pseudo_normal) < 0.0) {
    s.distance = -s.distance;
    s.gradient = -s.gradient;
    s.hessian = -s.hessian;
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// ObstacleMonitor

namespace {

// One obstacle in FCL: the object (world placement = pose * local) and, for meshes, the query.
struct FclObstacle {
  std::shared_ptr<fcl::CollisionGeometry<double>> geometry;
  std::unique_ptr<Object> object;           // placed by Check
  Transform local = Transform::Identity();  // shape frame -> obstacle frame p
  std::shared_ptr<const FclMeshDistance> mesh;
  bool moving = false;
};

FclObstacle BuildObstacle(const Obstacle& o) {
  ValidateObstacle(o);
  FclObstacle out;
  out.moving = !o.motion.IsStatic();
  std::shared_ptr<fcl::CollisionGeometry<double>> geometry;
  switch (o.shape) {
    case ObstacleShape::kSphere:
      geometry = std::make_shared<fcl::Sphere<double>>(o.radius);
      out.local = MakeTransform(Mat3::Identity(), o.center);
      break;
    case ObstacleShape::kBox: {
      Vec3 size = 2.0 * o.half_extents;
      if (o.dim == 2) size.z() = 2.0 * kHalfHeight2d;
      geometry = std::make_shared<fcl::Box<double>>(size);
      out.local = MakeTransform(o.orientation, o.center);
      break;
    }
    case ObstacleShape::kCapsule: {
      const Vec3 axis = o.to - o.from;
      geometry = std::make_shared<fcl::Capsule<double>>(o.radius, axis.norm());
      out.local = MakeTransform(RotationZTo(axis.normalized()), 0.5 * (o.from + o.to));
      break;
    }
    case ObstacleShape::kPolygon: {
      // a prism: vertices 0..n-1 at z = -h, n..2n-1 at z = +h; faces bottom, top, sides
      const int n = static_cast<int>(o.vertices.size());
      auto vertices = std::make_shared<std::vector<fcl::Vector3<double>>>();
      for (double z : {-kHalfHeight2d, kHalfHeight2d})
        for (const Vec2& p : o.vertices) vertices->emplace_back(p.x(), p.y(), z);
      auto faces = std::make_shared<std::vector<int>>();
      faces->push_back(n);  // bottom, seen from below: clockwise in the plane
      for (int k = n - 1; k >= 0; --k) faces->push_back(k);
      faces->push_back(n);  // top
      for (int k = 0; k < n; ++k) faces->push_back(n + k);
      for (int k = 0; k < n; ++k) {
        const int next = (k + 1) % n;
        faces->insert(faces->end(), {4, k, next, n + next, n + k});
      }
      geometry = std::make_shared<fcl::Convex<double>>(vertices, n + 2, faces);
      break;
    }
    case ObstacleShape::kMesh: {
      TriangleMesh mesh;
      if (const auto* fcl_mesh = dynamic_cast<const FclMeshDistance*>(o.mesh.get())) {
        mesh = fcl_mesh->mesh();
      } else if (const auto* core_mesh = dynamic_cast<const TriangleMeshDistance*>(o.mesh.get())) {
        mesh = core_mesh->mesh();
      } else {
        throw std::invalid_argument(
            "ObstacleMonitor: a mesh obstacle's query must be a TriangleMeshDistance or an "
            "FclMeshDistance");
      }
      out.mesh = std::make_shared<const FclMeshDistance>(std::move(mesh));
      // the broadphase object: the mesh's bounding box (the narrowphase is the BVH query)
      Vec3 lo, hi;
      out.mesh->Bounds(lo, hi);
      geometry = std::make_shared<fcl::Box<double>>(hi - lo);
      out.local = MakeTransform(Mat3::Identity(), 0.5 * (lo + hi));
      break;
    }
  }
  out.geometry = geometry;
  out.object = std::make_unique<Object>(geometry, out.local);
  return out;
}

// FCL's signed clearance of a sphere from the obstacle o, its object `placed` in the world.
double SphereClearance(const FclObstacle& o, const Object& placed, const Vec3& centre,
                       double radius) {
  if (o.mesh) {
    const Transform& world = placed.getTransform();
    // the BVH query in the mesh's own frame, signed by pseudo-normals
    const Transform pose = world * o.local.inverse();
    return o.mesh->Query(pose.inverse() * centre).distance - radius;
  }
  const Object sphere(std::make_shared<fcl::Sphere<double>>(radius),
                      MakeTransform(Mat3::Identity(), centre));
  // separated: FCL's distance (closed form for sphere-sphere, sphere-box and sphere-capsule,
  // GJK for the convex prism). FCL's own signed distance runs EPA, whose libccd extension
  // asserts on some sphere-box penetrations, so a penetration is measured by collide() instead.
  fcl::DistanceRequest<double> request;
  request.distance_tolerance = 1e-10;
  fcl::DistanceResult<double> result;
  const double distance = fcl::distance(&placed, &sphere, request, result);
  if (distance > 0.0) return distance;
  // in contact: the clearance is minus the penetration depth
  fcl::CollisionRequest<double> contact_request(1, true);
  fcl::CollisionResult<double> contact;
  fcl::collide(&placed, &sphere, contact_request, contact);
  if (!contact.isCollision()) return 0.0;  // touching
  double depth = 0.0;
  for (size_t c = 0; c < contact.numContacts(); ++c)
    depth = std::max(depth, contact.getContact(c).penetration_depth);
  return -depth;
}

Transform PoseTransform(const Obstacle& obstacle, double t) {
  const ObstaclePose pose = EvaluateObstaclePose(obstacle, t);
  return MakeTransform(pose.rotation, pose.origin);
}

}  // namespace

struct ObstacleMonitor::Impl {
  std::vector<Obstacle> model;
  std::vector<FclObstacle> obstacles;
  std::vector<double> radii;
  double margin = 0.0;
  std::vector<std::unique_ptr<Object>> robots;  // inflated spheres
  fcl::DynamicAABBTreeCollisionManager<double> robot_tree, obstacle_tree;
  bool registered = false;
  double placed_at = std::numeric_limits<double>::quiet_NaN();

  // Places every moving obstacle at time t.
  void Place(double t) {
    for (size_t k = 0; k < obstacles.size(); ++k) {
      FclObstacle& o = obstacles[k];
      if (!o.moving && registered) continue;
      o.object->setTransform(PoseTransform(model[k], t) * o.local);
      o.object->computeAABB();
    }
  }

  struct Accumulator {
    const Impl* monitor = nullptr;
    std::span<const Vec3> centres;
    ObstacleClearanceReport report;
  };

  // collide() callback: one candidate robot-obstacle pair (AABBs overlap). Returns false so
  // that the broadphase never stops early; the minimum is taken on (clearance, robot,
  // obstacle), so the result does not depend on the order of the calls.
  static bool AccumulatePair(Object* a, Object* b, void* data) {
    auto& acc = *static_cast<Accumulator*>(data);
    std::intptr_t ta = TagOf(a), tb = TagOf(b);
    if (ta < 0) std::swap(ta, tb);
    if (ta < 0 || tb >= 0) return false;  // not a robot-obstacle pair (cannot happen)
    const int i = static_cast<int>(ta);
    const int k = static_cast<int>(-tb - 1);
    const FclObstacle& o = acc.monitor->obstacles[k];
    const double c = SphereClearance(o, *o.object, acc.centres[i], acc.monitor->radii[i]);
    ObstacleClearanceReport& r = acc.report;
    ++r.candidate_pairs;
    if (c <= 0.0) ++r.contact_pairs;
    if (c < acc.monitor->margin) {
      const bool better =
          !r.exact || c < r.min_clearance ||
          (c == r.min_clearance && std::pair(i, k) < std::pair(r.robot, r.obstacle));
      if (better) {
        r.exact = true;
        r.min_clearance = c;
        r.robot = i;
        r.obstacle = k;
      }
    }
    return false;
  }
};

ObstacleMonitor::ObstacleMonitor(std::span<const Obstacle> obstacles,
                                 std::span<const double> robot_radii, double margin)
    : impl_(std::make_unique<Impl>()) {
  if (!(margin > 0.0) || !std::isfinite(margin))
    throw std::invalid_argument("ObstacleMonitor: margin must be positive and finite");
  Impl& m = *impl_;
  m.margin = margin;
  m.model.assign(obstacles.begin(), obstacles.end());
  for (size_t k = 0; k < obstacles.size(); ++k) {
    m.obstacles.push_back(BuildObstacle(obstacles[k]));
    m.obstacles.back().object->setUserData(Tag(-static_cast<std::intptr_t>(k) - 1));
  }
  const double inflation = margin * kInflationSlack;
  for (size_t i = 0; i < robot_radii.size(); ++i) {
    if (!(robot_radii[i] > 0.0) || !std::isfinite(robot_radii[i]))
      throw std::invalid_argument(
          "ObstacleMonitor: robot radius must be positive and finite (robot " + std::to_string(i) +
          ")");
    m.radii.push_back(robot_radii[i]);
    auto object = std::make_unique<Object>(
        std::make_shared<fcl::Sphere<double>>(robot_radii[i] + inflation), Transform::Identity());
    object->setUserData(Tag(static_cast<std::intptr_t>(i)));
    m.robots.push_back(std::move(object));
  }
}

ObstacleMonitor::~ObstacleMonitor() = default;
ObstacleMonitor::ObstacleMonitor(ObstacleMonitor&&) noexcept = default;
ObstacleMonitor& ObstacleMonitor::operator=(ObstacleMonitor&&) noexcept = default;

ObstacleClearanceReport ObstacleMonitor::Check(std::span<const Vec3> centres, double t) {
  Impl& m = *impl_;
  if (centres.size() != m.radii.size()) {
    std::fprintf(stderr, "regiontrack: ObstacleMonitor: centres must have robots() entries\n");
    std::abort();
  }
  for (size_t i = 0; i < centres.size(); ++i) {
    if (!centres[i].allFinite())
      throw std::domain_error("ObstacleMonitor::Check: centre of robot " + std::to_string(i) +
                              " is not finite");
    m.robots[i]->setTranslation(centres[i]);
    m.robots[i]->computeAABB();
  }
  m.Place(t);
  if (!m.registered) {
    std::vector<Object*> raw;
    for (auto& o : m.robots) raw.push_back(o.get());
    m.robot_tree.registerObjects(raw);
    m.robot_tree.setup();
    raw.clear();
    for (auto& o : m.obstacles) raw.push_back(o.object.get());
    m.obstacle_tree.registerObjects(raw);
    m.obstacle_tree.setup();
    m.registered = true;
  } else {
    m.robot_tree.update();
    m.obstacle_tree.update();
  }

  Impl::Accumulator acc;
  acc.monitor = &m;
  acc.centres = centres;
  if (!m.robots.empty() && !m.obstacles.empty())
    m.obstacle_tree.collide(&m.robot_tree, &acc, Impl::AccumulatePair);
  if (!acc.report.exact) acc.report.min_clearance = m.margin;
  return acc.report;
}

double ObstacleMonitor::Clearance(int obstacle, const Vec3& centre, double radius, double t) const {
  const Impl& m = *impl_;
  const FclObstacle& o = m.obstacles.at(obstacle);
  // placed at t, leaving the broadphase state untouched
  const Object placed(o.geometry, PoseTransform(m.model[obstacle], t) * o.local);
  return SphereClearance(o, placed, centre, radius);
}

int ObstacleMonitor::robots() const { return static_cast<int>(impl_->radii.size()); }
int ObstacleMonitor::obstacles() const { return static_cast<int>(impl_->obstacles.size()); }
double ObstacleMonitor::margin() const { return impl_->margin; }

}  // namespace rt
