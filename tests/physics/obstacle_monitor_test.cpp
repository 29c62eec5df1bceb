// Tests for physics/obstacle_monitor:
//  - FCL's narrowphase clearance of a sphere from every shape (2D and 3D, static and moving)
//    agrees with the controller's analytic distance (core/obstacle) at random points, outside
//    and inside, to 1e-6 m; a mesh obstacle against core/triangle_mesh's exact distance;
//  - Check() equals a brute-force loop over all robot-obstacle pairs (minimum, closest pair,
//    contacts) with fewer candidate pairs than all pairs;
//  - MakeFclMeshDistance (nearest triangle from FCL's BVH, pseudo-normal sign) agrees with core's
//    brute-force, winding-number TriangleMeshDistance in distance, gradient and Hessian, on a
//    convex and a concave mesh and on the shipped scenes/meshes/rock.obj, inside and outside;
//  - InjectFclMeshDistance swaps only the meshes' queries.
#include "physics/obstacle_monitor.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rt {
namespace {

Vec3 RandomPoint(std::mt19937& rng, int dim, double half) {
  std::uniform_real_distribution<double> u(-half, half);
  Vec3 v = Vec3::Zero();
  for (int k = 0; k < dim; ++k) v[k] = u(rng);
  return v;
}

/// Axis-aligned cube [-h, h]^3 with outward counter-clockwise faces.
TriangleMesh Cube(const Vec3& h) {
  TriangleMesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(),
                            (k & 4) ? h.z() : -h.z());
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

/// The cube with its top face (z = +h) replaced by four triangles meeting at a centre vertex
/// pushed down to z = -0.2 h: closed, consistently oriented and concave.
TriangleMesh DentedCube(const Vec3& h) {
  TriangleMesh m = Cube(h);
  // top face is {4, 5, 6}, {5, 7, 6} (vertices 4..7 at z = +h): replace it
  m.faces.erase(m.faces.begin() + 2, m.faces.begin() + 4);
  m.vertices.emplace_back(0.0, 0.0, -0.2 * h.z());
  const int c = 8;
  // top ring counter-clockwise seen from above: 4 (-,-), 5 (+,-), 7 (+,+), 6 (-,+)
  m.faces.push_back({4, 5, c});
  m.faces.push_back({5, 7, c});
  m.faces.push_back({7, 6, c});
  m.faces.push_back({6, 4, c});
  return m;
}

Obstacle MakeSphere(int dim, const Vec3& c, double radius) {
  Obstacle o;
  o.shape = ObstacleShape::kSphere;
  o.dim = dim;
  o.center = c;
  o.radius = radius;
  return o;
}

Obstacle MakeBox(int dim, const Vec3& c, const Vec3& h, const Mat3& orientation) {
  Obstacle o;
  o.shape = ObstacleShape::kBox;
  o.dim = dim;
  o.center = c;
  o.half_extents = h;
  o.orientation = orientation;
  return o;
}

Obstacle MakeCapsule(int dim, const Vec3& a, const Vec3& b, double radius) {
  Obstacle o;
  o.shape = ObstacleShape::kCapsule;
  o.dim = dim;
  o.from = a;
  o.to = b;
  o.radius = radius;
  return o;
}

Obstacle MakeMesh(const TriangleMesh& mesh) {
  Obstacle o;
  o.shape = ObstacleShape::kMesh;
  o.dim = 3;
  o.mesh = std::make_shared<TriangleMeshDistance>(mesh);
  return o;
}

std::vector<Obstacle> AllShapes(int dim) {
  std::vector<Obstacle> shapes;
  const Mat3 rot = dim == 2 ? AxisAngleRotation(Vec3::UnitZ(), 0.3)
                            : AxisAngleRotation(Vec3(0.2, -0.4, 1.0).normalized(), 0.7);
  const Vec3 z = dim == 2 ? Vec3(Vec3::Zero()) : Vec3(Vec3::UnitZ());
  shapes.push_back(MakeSphere(dim, Vec3(0.3, -0.2, 0.0) + 0.1 * z, 0.6));
  shapes.push_back(
      MakeBox(dim, Vec3(-0.2, 0.4, 0.0) + 0.2 * z, Vec3(0.5, 1.2, dim == 2 ? 0.0 : 0.4), rot));
  shapes.push_back(
      MakeCapsule(dim, Vec3(-1.0, 0.2, 0.0) - 0.3 * z, Vec3(1.5, 0.8, 0.0) + 0.5 * z, 0.3));
  if (dim == 2) {
    Obstacle p;
    p.shape = ObstacleShape::kPolygon;
    p.dim = 2;
    p.vertices = {{-1.0, -0.5}, {1.2, -0.7}, {1.5, 0.6}, {-0.2, 1.4}};
    shapes.push_back(p);
  } else {
    shapes.push_back(MakeMesh(Cube(Vec3(0.8, 0.5, 0.6))));
    shapes.push_back(MakeMesh(DentedCube(Vec3(0.7, 0.9, 0.6))));
  }
  return shapes;
}

void AddMotion(Obstacle& o) {
  o.motion.origin[0] = TimeFunction::Ramp(0.3, 0.4) + TimeFunction::Sinusoid(0, 0.5, 0.2, 0);
  o.motion.origin[1] = TimeFunction::Sinusoid(-0.2, 0.7, 0.1, 0.4);
  if (o.dim == 3) {
    o.motion.origin[2] = TimeFunction::Ramp(0.1, -0.2);
    o.motion.rotation_axis = Vec3(-0.3, 0.8, 0.5).normalized();
  }
  o.motion.rotation_angle = TimeFunction::Ramp(0.2, 0.6);
}

class ObstacleMonitorDimTest : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(Dims, ObstacleMonitorDimTest, ::testing::Values(2, 3),
                         [](const auto& info) { return std::to_string(info.param) + "d"; });

TEST_P(ObstacleMonitorDimTest, FclClearanceAgreesWithTheAnalyticDistance) {
  const int dim = GetParam();
  for (bool moving : {false, true}) {
    std::vector<Obstacle> shapes = AllShapes(dim);
    if (moving)
      for (Obstacle& o : shapes) AddMotion(o);
    const std::vector<double> radii = {0.1};
    ObstacleMonitor monitor(shapes, radii, 1.0);
    std::mt19937 rng(7 + dim + 10 * moving);
    std::uniform_real_distribution<double> time(0.0, 4.0), radius(0.05, 0.4);
    for (int k = 0; k < monitor.obstacles(); ++k) {
      const Obstacle& o = shapes[k];
      int outside = 0, inside = 0;
      for (int trial = 0; trial < 1000; ++trial) {
        const double t = moving ? time(rng) : 0.0;
        const ObstaclePose pose = EvaluateObstaclePose(o, t);
        const Vec3 x = pose.origin + RandomPoint(rng, dim, 2.0);
        const double r = radius(rng);
        const double analytic = DistanceToObstacle(o, pose, x).distance - r;
        // FCL's signed distance inside is the penetration depth, which for a sphere whose
        // centre is inside the shape is not |d| + r in general: compare where it is defined
        // alike, i.e. clearance > 0, and centres strictly inside (depth = r - d).
        const double fcl = monitor.Clearance(k, x, r, t);
        SCOPED_TRACE(testing::Message()
                     << ObstacleShapeName(o.shape) << " dim " << dim << " moving " << moving
                     << " x " << x.transpose() << " r " << r);
        if (analytic > 1e-3) {
          EXPECT_NEAR(fcl, analytic, 1e-6);
          ++outside;
        } else if (analytic + r < -1e-3) {
          EXPECT_LT(fcl, 0.0);
          if (o.shape == ObstacleShape::kMesh) {
            EXPECT_NEAR(fcl, analytic, 1e-9);
          }
          ++inside;
        }
      }
      EXPECT_GT(outside, 100) << ObstacleShapeName(o.shape);
      EXPECT_GT(inside, 3) << ObstacleShapeName(o.shape);
    }
  }
}

TEST_P(ObstacleMonitorDimTest, CheckEqualsBruteForceOverAllPairs) {
  const int dim = GetParam();
  std::mt19937 rng(100 + dim);
  // a field of obstacles of every shape, some moving, and many robots among them
  std::vector<Obstacle> obstacles;
  for (int copy = 0; copy < 6; ++copy) {
    for (Obstacle o : AllShapes(dim)) {
      const Vec3 shift = RandomPoint(rng, dim, 12.0);
      o.motion.origin[0] = TimeFunction::Constant(shift.x());
      o.motion.origin[1] = TimeFunction::Constant(shift.y());
      if (dim == 3) o.motion.origin[2] = TimeFunction::Constant(shift.z());
      if (copy % 2 == 1) o.motion.rotation_angle = TimeFunction::Ramp(0.1, 0.5);
      obstacles.push_back(o);
    }
  }
  const int n = 300;
  std::uniform_real_distribution<double> radius(0.05, 0.3);
  std::vector<double> radii;
  for (int i = 0; i < n; ++i) radii.push_back(radius(rng));
  int exact_seen = 0, contacts_seen = 0;
  for (double margin : {0.05, 0.5}) {
    ObstacleMonitor monitor(obstacles, radii, margin);
    for (double t : {0.0, 0.7, 1.9}) {
      std::vector<Vec3> centres;
      for (int i = 0; i < n; ++i) centres.push_back(RandomPoint(rng, dim, 14.0));
      const ObstacleClearanceReport got = monitor.Check(centres, t);
      ObstacleClearanceReport want;
      want.min_clearance = margin;
      for (int i = 0; i < n; ++i) {
        for (int k = 0; k < monitor.obstacles(); ++k) {
          const double c = monitor.Clearance(k, centres[i], radii[i], t);
          if (c <= 0.0) ++want.contact_pairs;
          if (c < margin && (!want.exact || c < want.min_clearance)) {
            want.exact = true;
            want.min_clearance = c;
            want.robot = i;
            want.obstacle = k;
          }
        }
      }
      SCOPED_TRACE(testing::Message() << "margin " << margin << " t " << t);
      EXPECT_EQ(got.exact, want.exact);
      EXPECT_EQ(got.min_clearance, want.min_clearance);
      EXPECT_EQ(got.robot, want.robot);
      EXPECT_EQ(got.obstacle, want.obstacle);
      EXPECT_EQ(got.contact_pairs, want.contact_pairs);
      EXPECT_LT(got.candidate_pairs, n * monitor.obstacles() / 10);
      exact_seen += want.exact;
      contacts_seen += want.contact_pairs;
    }
  }
  EXPECT_GT(exact_seen, 3);
  EXPECT_GT(contacts_seen, 3);
}

TEST(ObstacleMonitor, ReportsTheClosestPairAndTheMarginWhenFar) {
  const std::vector<Obstacle> obstacles = {
      MakeSphere(2, Vec3(0, 0, 0), 1.0),
      MakeBox(2, Vec3(5, 0, 0), Vec3(1, 1, 0), Mat3::Identity())};
  const std::vector<double> radii = {0.2, 0.2};
  ObstacleMonitor monitor(obstacles, radii, 0.5);
  // far from both: "at least the margin"
  std::vector<Vec3> centres = {Vec3(0, 3, 0), Vec3(5, 3, 0)};
  ObstacleClearanceReport r = monitor.Check(centres, 0.0);
  EXPECT_FALSE(r.exact);
  EXPECT_EQ(r.min_clearance, 0.5);
  EXPECT_EQ(r.robot, -1);
  // robot 1 at 0.1 m from the box's face, robot 0 at 0.3 m from the circle
  centres = {Vec3(0, 1.5, 0), Vec3(5, 1.3, 0)};
  r = monitor.Check(centres, 0.0);
  EXPECT_TRUE(r.exact);
  EXPECT_NEAR(r.min_clearance, 0.1, 1e-9);
  EXPECT_EQ(r.robot, 1);
  EXPECT_EQ(r.obstacle, 1);
  EXPECT_EQ(r.contact_pairs, 0);
  // robot 0 penetrating the circle by 0.05 m: contact
  centres = {Vec3(0, 1.15, 0), Vec3(5, 3, 0)};
  r = monitor.Check(centres, 0.0);
  EXPECT_NEAR(r.min_clearance, -0.05, 1e-6);
  EXPECT_EQ(r.robot, 0);
  EXPECT_EQ(r.obstacle, 0);
  EXPECT_EQ(r.contact_pairs, 1);
}

TEST(ObstacleMonitor, RejectsBadInput) {
  const std::vector<Obstacle> obstacles = {MakeSphere(2, Vec3::Zero(), 1.0)};
  const std::vector<double> ok = {0.1}, bad = {0.0};
  EXPECT_THROW(ObstacleMonitor(obstacles, bad, 0.5), std::invalid_argument);
  EXPECT_THROW(ObstacleMonitor(obstacles, ok, 0.0), std::invalid_argument);
  std::vector<Obstacle> broken = {MakeSphere(2, Vec3::Zero(), -1.0)};
  EXPECT_THROW(ObstacleMonitor(broken, ok, 0.5), std::invalid_argument);
  ObstacleMonitor monitor(obstacles, ok, 0.5);
  const std::vector<Vec3> nan = {Vec3(std::nan(""), 0, 0)};
  EXPECT_THROW(monitor.Check(nan, 0.0), std::domain_error);
}

/// The closed mesh of the shipped scene gate3d (scenes/meshes/rock.obj): "v x y z" and
/// "f a b c" lines only, read here so that the physics test does not depend on scenes/.
TriangleMesh ShippedRock() {
  std::ifstream in(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/meshes/rock.obj");
  TriangleMesh m;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    if (kind == "v") {
      Vec3 p;
      words >> p.x() >> p.y() >> p.z();
      m.vertices.push_back(p);
    } else if (kind == "f") {
      std::array<int, 3> f{};
      for (int& k : f) {
        std::string token;
        words >> token;
        k = std::stoi(token.substr(0, token.find('/'))) - 1;
      }
      m.faces.push_back(f);
    }
  }
  return m;
}

TEST(FclMeshDistance, AgreesWithCoreBruteForceDistance) {
  const TriangleMesh rock = ShippedRock();
  ASSERT_GE(rock.faces.size(), 20u);
  ASSERT_EQ(CheckClosed(rock), "");
  for (const TriangleMesh& mesh :
       {Cube(Vec3(0.8, 0.5, 0.6)), DentedCube(Vec3(0.7, 0.9, 0.6)), rock}) {
    const TriangleMeshDistance core(mesh);
    const auto fcl = MakeFclMeshDistance(mesh);
    const FclNearestTriangle search(mesh);
    ASSERT_TRUE(fcl->searched());
    ASSERT_FALSE(core.searched());
    Vec3 lo, hi, clo, chi;
    fcl->Bounds(lo, hi);
    core.Bounds(clo, chi);
    EXPECT_EQ(lo, clo);
    EXPECT_EQ(hi, chi);
    const Vec3 mid = 0.5 * (lo + hi), half = 0.8 * (hi - lo);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int inside = 0, outside = 0;
    for (int trial = 0; trial < 3000; ++trial) {
      const Vec3 y = mid + Vec3(u(rng), u(rng), u(rng)).cwiseProduct(half);
      const DistanceSample want = core.Query(y);
      const DistanceSample got = fcl->Query(y);
      SCOPED_TRACE(testing::Message() << "faces " << mesh.faces.size() << " y " << y.transpose());
      EXPECT_NEAR(got.distance, want.distance, 1e-12);
      EXPECT_LT((got.gradient - want.gradient).norm(), 1e-9);
      EXPECT_LT((got.hessian - want.hessian).norm(), 1e-6 * (1.0 + want.hessian.norm()));
      // FCL's own point-to-triangle distance, as the monitor uses it
      int face = -1;
      const double surface = search.SurfaceDistance(y, face);
      EXPECT_NEAR(surface, std::abs(want.distance), 1e-9);
      (want.distance < 0.0 ? inside : outside) += 1;
    }
    EXPECT_GT(inside, 100);
    EXPECT_GT(outside, 1000);
  }
}

TEST(FclMeshDistance, IsInjectableAsTheControllersMeshQuery) {
  // the controller measures a mesh obstacle through the query it is given: with FCL's the world
  // distance equals the one with core's, also for a moving obstacle
  const TriangleMesh mesh = DentedCube(Vec3(0.7, 0.9, 0.6));
  Obstacle with_core = MakeMesh(mesh);
  AddMotion(with_core);
  std::vector<Obstacle> injected = {with_core, MakeSphere(3, Vec3::Zero(), 1.0)};
  InjectFclMeshDistance(injected);
  const Obstacle& with_fcl = injected[0];
  ASSERT_NE(with_fcl.mesh, with_core.mesh);
  ASSERT_TRUE(dynamic_cast<const TriangleMeshDistance&>(*with_fcl.mesh).searched());
  EXPECT_EQ(injected[1].mesh, nullptr);
  ValidateObstacle(with_fcl);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 300; ++trial) {
    const double t = 0.01 * trial;
    const ObstaclePose pose = EvaluateObstaclePose(with_core, t);
    const Vec3 x = pose.origin + RandomPoint(rng, 3, 1.5);
    const ObstacleDistance a = DistanceToObstacle(with_core, pose, x);
    const ObstacleDistance b = DistanceToObstacle(with_fcl, pose, x);
    EXPECT_NEAR(a.distance, b.distance, 1e-12);
    EXPECT_LT((a.gradient - b.gradient).norm(), 1e-9);
    EXPECT_NEAR(a.distance_rate, b.distance_rate, 1e-9);
    EXPECT_LT((a.gradient_rate - b.gradient_rate).norm(), 1e-6 * (1.0 + a.gradient_rate.norm()));
  }
  // and the monitor accepts a mesh given by FCL's query
  const std::vector<Obstacle> obstacles = {with_fcl};
  const std::vector<double> radii = {0.1};
  ObstacleMonitor monitor(obstacles, radii, 0.5);
  EXPECT_EQ(monitor.obstacles(), 1);
}

TEST(FclMeshDistance, RejectsAnOpenMesh) {
  TriangleMesh open = Cube(Vec3::Ones());
  open.faces.pop_back();
  EXPECT_THROW(MakeFclMeshDistance(open), std::invalid_argument);
}

}  // namespace
}  // namespace rt
