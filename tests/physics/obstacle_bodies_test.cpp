// Tests for the obstacles in physics/bullet_world (static and kinematic bodies), measured with
// the independent FCL check of physics/obstacle_monitor:
//  - a robot driven into each shape (2D: sphere, box, capsule, polygon; 3D: sphere, box,
//    capsule, mesh) is stopped at its surface: without the obstacle it passes, with it FCL's
//    clearance never goes below a small penetration and ends near 0;
//  - a moving (kinematic) obstacle is where its motion says at every step and pushes a robot at
//    rest ahead of it;
//  - robots that pass through each other (contacts = false) still collide with obstacles;
//  - two worlds driven alike are bit-identical.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "physics/bullet_world.h"
#include "physics/obstacle_monitor.h"

namespace rt {
namespace {

Obstacle Shape(int dim, ObstacleShape shape) {
  Obstacle o;
  o.dim = dim;
  o.shape = shape;
  switch (shape) {
    case ObstacleShape::kSphere:
      o.radius = 0.8;
      break;
    case ObstacleShape::kBox:
      o.half_extents = Vec3(0.5, 1.0, dim == 3 ? 1.0 : 0.0);
      o.orientation = AxisAngleRotation(Vec3::UnitZ(), 0.2);
      break;
    case ObstacleShape::kCapsule:
      o.from = Vec3(0.0, -1.0, dim == 3 ? -0.5 : 0.0);
      o.to = Vec3(0.0, 1.0, dim == 3 ? 0.5 : 0.0);
      o.radius = 0.3;
      break;
    case ObstacleShape::kPolygon:
      o.vertices = {{-0.5, -1.0}, {0.6, -0.8}, {0.4, 1.0}, {-0.6, 0.7}};
      break;
    case ObstacleShape::kMesh: {
      TriangleMesh m;
      const Vec3 h(0.5, 0.8, 0.7);
      for (int k = 0; k < 8; ++k)
        m.vertices.emplace_back((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(),
                                (k & 4) ? h.z() : -h.z());
      m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
      o.mesh = std::make_shared<TriangleMeshDistance>(m);
      break;
    }
  }
  return o;
}

struct DriveResult {
  double min_clearance = 1e9;  ///< FCL, over the run
  double final_clearance = 0.0;
  double final_x = 0.0;
};

// One robot of radius 0.2 starting at x = -3 with 2 m/s towards +x, pushed by 5 N, for 3 s.
DriveResult DriveInto(const std::vector<Obstacle>& obstacles, const Obstacle& measured,
                      bool contacts) {
  BulletWorldOptions options;
  options.dim = measured.dim;
  options.dt = 1e-3;
  options.contacts = contacts;
  const std::vector<PhysicsRobot> robots = {{Vec3(-3, 0.1, 0), Vec3(2, 0, 0), 0.2, 1.0}};
  BulletWorld world(options, robots, obstacles);
  const std::vector<double> radii = {0.2};
  const std::vector<Obstacle> one = {measured};
  ObstacleMonitor monitor(one, radii, 10.0);
  std::vector<Vec3> x(1), v(1);
  const std::vector<Vec3> force = {Vec3(5, 0, 0)};
  DriveResult run;
  for (int step = 0; step < 3000; ++step) {
    world.ReadState(x, v);
    const ObstacleClearanceReport r = monitor.Check(x, step * options.dt);
    run.min_clearance = std::min(run.min_clearance, r.min_clearance);
    world.PlaceObstacles(step * options.dt);
    world.ApplyForces(force);
    world.Step();
  }
  world.ReadState(x, v);
  run.final_clearance = monitor.Check(x, 3.0).min_clearance;
  run.final_x = x[0].x();
  return run;
}

TEST(ObstacleBodies, EveryShapeStopsARobotAtItsSurface) {
  for (int dim : {2, 3}) {
    std::vector<ObstacleShape> shapes = {ObstacleShape::kSphere, ObstacleShape::kBox,
                                         ObstacleShape::kCapsule};
    shapes.push_back(dim == 2 ? ObstacleShape::kPolygon : ObstacleShape::kMesh);
    for (ObstacleShape shape : shapes) {
      const Obstacle o = Shape(dim, shape);
      SCOPED_TRACE(testing::Message() << ObstacleShapeName(shape) << " dim " << dim);
      // without the body the robot passes straight through the shape
      const DriveResult passed = DriveInto({}, o, true);
      EXPECT_LT(passed.min_clearance, -0.3);
      EXPECT_GT(passed.final_x, 5.0);
      // with it, contact holds the robot at the surface
      const DriveResult blocked = DriveInto({o}, o, true);
      EXPECT_GT(blocked.min_clearance, -0.03);
      EXPECT_LT(std::abs(blocked.final_clearance), 0.03);
      EXPECT_LT(blocked.final_x, 0.0);
      // and so it does when robots pass through each other
      const DriveResult no_robot_contacts = DriveInto({o}, o, false);
      EXPECT_EQ(no_robot_contacts.final_x, blocked.final_x);
    }
  }
}

TEST(ObstacleBodies, AMovingObstacleIsPlacedEveryStepAndPushesARobot) {
  Obstacle o = Shape(2, ObstacleShape::kBox);
  o.motion.origin[0] = TimeFunction::Ramp(-3.0, 1.5);  // moves along +x at 1.5 m/s
  o.motion.rotation_angle = TimeFunction::Constant(0.0);
  BulletWorldOptions options;
  options.dt = 1e-3;
  const std::vector<PhysicsRobot> robots = {{Vec3(0, 0, 0), Vec3::Zero(), 0.2, 1.0}};
  const std::vector<Obstacle> obstacles = {o};
  BulletWorld world(options, robots, obstacles);
  std::vector<Vec3> x(1), v(1);
  const std::vector<Vec3> none = {Vec3::Zero()};
  for (int step = 0; step < 4000; ++step) {
    const double t = step * options.dt;
    world.PlaceObstacles(t);
    EXPECT_EQ(world.ObstacleOrigin(0).x(), -3.0 + 1.5 * t);
    world.ApplyForces(none);
    world.Step();
  }
  world.ReadState(x, v);
  // pushed ahead of the box's face, moving with it
  EXPECT_GT(x[0].x(), -3.0 + 1.5 * 3.9);
  EXPECT_NEAR(v[0].x(), 1.5, 0.1);
}

TEST(ObstacleBodies, TwoWorldsDrivenAlikeAreBitIdentical) {
  Obstacle moving = Shape(3, ObstacleShape::kMesh);
  moving.motion.origin[0] = TimeFunction::Sinusoid(0.0, 1.0, 0.5, 0.0);
  moving.motion.rotation_axis = Vec3(0, 0, 1);
  moving.motion.rotation_angle = TimeFunction::Ramp(0.0, 1.0);
  const std::vector<Obstacle> obstacles = {moving, Shape(3, ObstacleShape::kSphere)};
  BulletWorldOptions options;
  options.dim = 3;
  std::vector<PhysicsRobot> robots;
  for (int i = 0; i < 20; ++i)
    robots.push_back({Vec3(-2.0 + 0.2 * i, 0.05 * i, 0.1), Vec3(0.5, 0, 0), 0.08, 1.0});
  BulletWorld a(options, robots, obstacles), b(options, robots, obstacles);
  std::vector<Vec3> xa(20), va(20), xb(20), vb(20), force(20, Vec3(1, 0, 0));
  for (int step = 0; step < 2000; ++step) {
    for (BulletWorld* w : {&a, &b}) {
      w->PlaceObstacles(step * 1e-3);
      w->ApplyForces(force);
      w->Step();
    }
  }
  a.ReadState(xa, va);
  b.ReadState(xb, vb);
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(xa[i], xb[i]);
    EXPECT_EQ(va[i], vb[i]);
  }
}

}  // namespace
}  // namespace rt
