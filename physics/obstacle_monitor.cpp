#include "physics/obstacle_monitor.h"

// The one file of the obstacle check that includes FCL.
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/geometry/shape/triangle_p.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/detail/gjk_solver_libccd.h>
#include <fcl/narrowphase/distance.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace rt {
namespace {

using Object = fcl::CollisionObject<double>;
using Transform = fcl::Transform3<double>;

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
// FclNearestTriangle

// The triangles as FCL objects (fcl::TriangleP) in a DynamicAABBTreeCollisionManager: the
// nearest one from the tree's distance() traversal (AABB bounds prune), each leaf measured by
// FCL's closed-form sphere-triangle distance. FCL's BVHModel-shape distance would fit a bounding
// volume to the probe and copy vertices on every query (heap allocations); this path makes none.
struct FclNearestTriangle::Impl {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> faces;
  std::vector<std::unique_ptr<Object>> triangles;  // user data: the face index
  fcl::DynamicAABBTreeCollisionManager<double> tree;
  fcl::detail::GJKSolver_libccd<double> solver;
};

namespace {

struct NearestSearch {
  const std::vector<Vec3>* vertices = nullptr;
  const std::vector<std::array<int, 3>>* faces = nullptr;
  const fcl::detail::GJKSolver_libccd<double>* solver = nullptr;
  fcl::Sphere<double> probe{0.0};
  Vec3 y;
  double best = std::numeric_limits<double>::infinity();
  int face = -1;
};

// distance() callback: one triangle whose bounds are nearer than the best distance so far.
bool NearestTriangleLeaf(Object* a, Object* b, void* data, double& min_dist) {
  auto& d = *static_cast<NearestSearch*>(data);
  const Object* triangle = TagOf(a) >= 0 ? a : b;
  const int k = static_cast<int>(TagOf(triangle));
  const auto& f = (*d.faces)[k];
  const auto& v = *d.vertices;
  double distance = 0.0;
  if (!d.solver->shapeTriangleDistance(d.probe, MakeTransform(Mat3::Identity(), d.y), v[f[0]],
                                       v[f[1]], v[f[2]], &distance, nullptr, nullptr))
    distance = 0.0;  // on the triangle
  if (distance < d.best || (distance == d.best && k < d.face)) {
    d.best = distance;
    d.face = k;
  }
  min_dist = d.best;
  return false;
}

}  // namespace

FclNearestTriangle::FclNearestTriangle(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.vertices = mesh.vertices;
  m.faces = mesh.faces;
  std::vector<Object*> raw;
  for (size_t k = 0; k < m.faces.size(); ++k) {
    const auto& f = m.faces[k];
    auto shape = std::make_shared<fcl::TriangleP<double>>(m.vertices[f[0]], m.vertices[f[1]],
                                                          m.vertices[f[2]]);
    m.triangles.push_back(std::make_unique<Object>(shape, Transform::Identity()));
    m.triangles.back()->setUserData(Tag(static_cast<std::intptr_t>(k)));
    raw.push_back(m.triangles.back().get());
  }
  m.tree.registerObjects(raw);
  m.tree.setup();
}

FclNearestTriangle::~FclNearestTriangle() = default;

double FclNearestTriangle::SurfaceDistance(const Vec3& y, int& face) const {
  const Impl& m = *impl_;
  // the probe: a point at y. Its shape is this call's own, on the stack (FCL's object
  // constructor rewrites the shape's local bounds, so concurrent calls cannot share one), held
  // by a non-owning shared_ptr (the aliasing constructor with no owner: no control block, no
  // allocation); the probe and its shape both end with this call. Before, a thread_local shape
  // allocated on a thread's first call, which could fall in a run's later steps.
  fcl::Sphere<double> point_shape(0.0);
  const std::shared_ptr<fcl::Sphere<double>> point(std::shared_ptr<void>(), &point_shape);
  Object probe(point, MakeTransform(Mat3::Identity(), y));
  probe.setUserData(Tag(-1));
  NearestSearch search;
  search.vertices = &m.vertices;
  search.faces = &m.faces;
  search.solver = &m.solver;
  search.y = y;
  m.tree.distance(&probe, &search, NearestTriangleLeaf);
  face = search.face;
  if (face < 0 || face >= static_cast<int>(m.faces.size())) {
    std::fprintf(stderr, "regiontrack: FclNearestTriangle: FCL returned no triangle\n");
    std::abort();
  }
  return search.best;
}

int FclNearestTriangle::NearestFace(const Vec3& y) const {
  int face = -1;
  SurfaceDistance(y, face);
  return face;
}

std::shared_ptr<const TriangleMeshDistance> MakeFclMeshDistance(TriangleMesh mesh) {
  const std::string closed = CheckClosed(mesh);
  if (!closed.empty()) throw std::invalid_argument("MakeFclMeshDistance: mesh " + closed);
  auto search = std::make_shared<const FclNearestTriangle>(mesh);
  return std::make_shared<const TriangleMeshDistance>(std::move(mesh), std::move(search));
}

void InjectFclMeshDistance(std::vector<Obstacle>& obstacles) {
  for (Obstacle& o : obstacles) {
    if (o.shape != ObstacleShape::kMesh || !o.mesh || !o.mesh->Triangles()) continue;
    o.mesh = MakeFclMeshDistance(*o.mesh->Triangles());
  }
}

// ---------------------------------------------------------------------------------------------
// ObstacleMonitor

namespace {

// One obstacle in FCL: the object (world placement = pose * local) and, for meshes, the query.
struct FclObstacle {
  std::shared_ptr<fcl::CollisionGeometry<double>> geometry;
  std::unique_ptr<Object> object;                      // placed by Check
  Transform local = Transform::Identity();             // shape frame -> obstacle frame p
  std::shared_ptr<const FclNearestTriangle> mesh;      // FCL's distance to the surface
  std::shared_ptr<const TriangleMeshDistance> inside;  // its sign (pseudo-normals)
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
      // a closed triangulated prism, vertices 0..n-1 at z = -h and n..2n-1 at z = +h, measured
      // like a mesh (FCL's sphere-triangle distance over an AABB tree, exact and allocation-free;
      // FCL's GJK on an fcl::Convex allocates on every query)
      const int n = static_cast<int>(o.vertices.size());
      TriangleMesh prism;
      for (double z : {-kHalfHeight2d, kHalfHeight2d})
        for (const Vec2& p : o.vertices) prism.vertices.emplace_back(p.x(), p.y(), z);
      for (int k = 1; k + 1 < n; ++k) {
        prism.faces.push_back({0, k + 1, k});          // bottom, outward is -z
        prism.faces.push_back({n, n + k, n + k + 1});  // top, outward is +z
      }
      for (int k = 0; k < n; ++k) {
        const int next = (k + 1) % n;
        prism.faces.push_back({k, next, n + next});  // side of the edge k -> k + 1
        prism.faces.push_back({k, n + next, n + k});
      }
      out.mesh = std::make_shared<const FclNearestTriangle>(prism);
      out.inside = MakeFclMeshDistance(std::move(prism));
      Vec3 lo, hi;
      out.inside->Bounds(lo, hi);
      geometry = std::make_shared<fcl::Box<double>>(hi - lo);
      out.local = MakeTransform(Mat3::Identity(), 0.5 * (lo + hi));
      break;
    }
    case ObstacleShape::kMesh: {
      const TriangleMesh* mesh = o.mesh->Triangles();
      if (!mesh)
        throw std::invalid_argument(
            "ObstacleMonitor: a mesh obstacle's query must have triangles (a "
            "TriangleMeshDistance)");
      out.mesh = std::make_shared<const FclNearestTriangle>(*mesh);
      out.inside = MakeFclMeshDistance(*mesh);
      // the broadphase object: the mesh's bounding box (the narrowphase is the triangle search)
      Vec3 lo, hi;
      out.inside->Bounds(lo, hi);
      geometry = std::make_shared<fcl::Box<double>>(hi - lo);
      out.local = MakeTransform(Mat3::Identity(), 0.5 * (lo + hi));
      break;
    }
  }
  out.geometry = geometry;
  out.object = std::make_unique<Object>(geometry, out.local);
  return out;
}

// FCL's signed clearance of a sphere (`shape`, of radius `radius`) from the obstacle o, its
// object `placed` in the world. Allocates nothing unless the two are in contact.
double SphereClearance(const FclObstacle& o, const Object& placed,
                       const std::shared_ptr<fcl::Sphere<double>>& shape, const Vec3& centre,
                       double radius) {
  if (o.mesh) {
    const Transform& world = placed.getTransform();
    // FCL's point-to-triangle distance in the mesh's own frame, signed by pseudo-normals
    const Transform pose = world * o.local.inverse();
    const Vec3 y = pose.inverse() * centre;
    int face = -1;
    const double d = o.mesh->SurfaceDistance(y, face);
    return (o.inside->Query(y).distance < 0.0 ? -d : d) - radius;
  }
  const Object sphere(shape, MakeTransform(Mat3::Identity(), centre));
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
  std::vector<std::unique_ptr<Object>> robots;                     // inflated spheres (broadphase)
  std::vector<std::shared_ptr<fcl::Sphere<double>>> robot_shapes;  // true radii (narrowphase)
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
    const double c = SphereClearance(o, *o.object, acc.monitor->robot_shapes[i], acc.centres[i],
                                     acc.monitor->radii[i]);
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
    m.robot_shapes.push_back(std::make_shared<fcl::Sphere<double>>(robot_radii[i]));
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
  return SphereClearance(o, placed, std::make_shared<fcl::Sphere<double>>(radius), centre, radius);
}

int ObstacleMonitor::robots() const { return static_cast<int>(impl_->radii.size()); }
int ObstacleMonitor::obstacles() const { return static_cast<int>(impl_->obstacles.size()); }
double ObstacleMonitor::margin() const { return impl_->margin; }

}  // namespace rt
