#include "physics/bullet_world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

namespace rt {
namespace {

// State of all robots after the last step.
struct State {
  std::vector<Vec3> x, v;
  explicit State(int n) : x(n), v(n) {}
  void Read(const BulletWorld& world) { world.ReadState(x, v); }
};

// One robot at rest at x0, no neighbours.
BulletWorld OneRobot(int dim, double dt, const Vec3& x0, double mass, double gravity = 0.0) {
  BulletWorldOptions options;
  options.dim = dim;
  options.dt = dt;
  options.gravity = gravity;
  const PhysicsRobot robot{x0, Vec3::Zero(), 0.5, mass};
  return BulletWorld(options, std::span(&robot, 1));
}

// Largest position and velocity errors against the exact solution of M xdd + eta xd = F, x(0) =
// x0, xd(0) = 0, over `steps` steps, with the damping force -eta v computed from ReadState each
// step (as the app applies damping):
//   x(t) = x0 + (F / eta) t - (M F / eta^2) (1 - exp(-eta t / M)),
//   v(t) = (F / eta) (1 - exp(-eta t / M)).
struct Errors {
  double x = 0.0, v = 0.0;
};
Errors DampedErrors(int dim, double dt, int steps) {
  const double M = 2.5, eta = 1.5;
  const Vec3 F = dim == 2 ? Vec3(1.2, -0.7, 0.0) : Vec3(1.2, -0.7, 0.4);
  const Vec3 x0(0.3, -0.2, 0.0);
  BulletWorld world = OneRobot(dim, dt, x0, M);
  State s(1);
  Errors e;
  for (int k = 1; k <= steps; ++k) {
    s.Read(world);
    const Vec3 force = F - eta * s.v[0];
    world.ApplyForces(std::span(&force, 1));
    world.Step();
    s.Read(world);
    const double t = k * dt;
    const double decay = 1.0 - std::exp(-eta * t / M);
    const Vec3 x = x0 + (F / eta) * t - (M / (eta * eta)) * decay * F;
    const Vec3 v = (F / eta) * decay;
    e.x = std::max(e.x, (s.x[0] - x).norm());
    e.v = std::max(e.v, (s.v[0] - v).norm());
  }
  return e;
}

class BulletWorldDimTest : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(Dims, BulletWorldDimTest, ::testing::Values(2, 3),
                         [](const auto& info) { return std::to_string(info.param) + "d"; });

// Bullet's step is semi-implicit Euler (v += dt F / M, then x += dt v), first order: over 3 s
// the position error stays below dt |F| / eta (the right Riemann sum of the increasing speed
// overshoots by at most dt v_max, v_max = |F| / eta) and the velocity error below
// dt |F| / (2 M) (q^k against exp(-k eta dt / M) with q = 1 - eta dt / M). Halving dt halves
// both errors.
TEST_P(BulletWorldDimTest, MatchesExactDampedSolution) {
  const int dim = GetParam();
  const double F_norm = dim == 2 ? std::hypot(1.2, 0.7) : std::sqrt(1.44 + 0.49 + 0.16);
  const double dt = 1e-3;
  const Errors e = DampedErrors(dim, dt, 3000);
  EXPECT_LT(e.x, dt * F_norm / 1.5);
  EXPECT_LT(e.v, dt * F_norm / (2.0 * 2.5));
  EXPECT_GT(e.x, 0.0);  // the test does measure something

  const Errors half = DampedErrors(dim, dt / 2, 6000);
  EXPECT_NEAR(e.x / half.x, 2.0, 0.1);
  EXPECT_NEAR(e.v / half.v, 2.0, 0.1);
}

TEST_P(BulletWorldDimTest, ZeroForceKeepsRobotStill) {
  const int dim = GetParam();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::vector<PhysicsRobot> robots;
  for (int i = 0; i < 20; ++i) {
    robots.push_back({Vec3(u(rng), u(rng), dim == 3 ? u(rng) : 0.0), Vec3::Zero(), 0.3, 1.7});
  }
  BulletWorld world({.dim = dim}, robots);
  const std::vector<Vec3> zero(robots.size(), Vec3::Zero());
  State s(world.size());
  for (int k = 0; k < 1000; ++k) {
    world.ApplyForces(zero);
    world.Step();
  }
  s.Read(world);
  for (size_t i = 0; i < robots.size(); ++i) {
    EXPECT_EQ(s.x[i], robots[i].position) << i;
    EXPECT_EQ(s.v[i], Vec3::Zero()) << i;
  }
}

TEST(BulletWorldTest, PlanarWorldKeepsZExactlyZero) {
  // a crowd pulled together by forces with a z component: contacts and forces both tried
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<PhysicsRobot> robots;
  for (int i = 0; i < 30; ++i)
    robots.push_back({Vec3(u(rng), u(rng), 0.0), Vec3::Zero(), 0.4, 1.0});
  BulletWorld world({.dim = 2}, robots);
  State s(world.size());
  std::vector<Vec3> f(world.size());
  for (int k = 0; k < 2000; ++k) {
    s.Read(world);
    for (int i = 0; i < world.size(); ++i) f[i] = -5.0 * s.x[i] - s.v[i] + Vec3(0, 0, u(rng));
    world.ApplyForces(f);
    world.Step();
    s.Read(world);
    for (int i = 0; i < world.size(); ++i) {
      ASSERT_EQ(s.x[i].z(), 0.0) << "robot " << i << " step " << k;
      ASSERT_EQ(s.v[i].z(), 0.0) << "robot " << i << " step " << k;
    }
  }
}

// Free fall in 3D: semi-implicit Euler gives z_k = z0 - g dt^2 k (k + 1) / 2, so against
// z0 - g t^2 / 2 the error is g dt t / 2; velocity -g t up to rounding. Applying (zero) forces
// each step does not remove gravity.
TEST(BulletWorldTest, GravityFallsAsHalfGTSquared) {
  const double g = 9.81, dt = 1e-3;
  BulletWorld world = OneRobot(3, dt, Vec3(1.0, 2.0, 10.0), 3.0, g);
  State s(1);
  const Vec3 zero = Vec3::Zero();
  for (int k = 1; k <= 1000; ++k) {
    world.ApplyForces(std::span(&zero, 1));
    world.Step();
    s.Read(world);
    const double t = k * dt;
    ASSERT_NEAR(s.x[0].z(), 10.0 - 0.5 * g * t * t, 0.5 * g * dt * t * 1.0001 + 1e-12) << k;
    ASSERT_NEAR(s.v[0].z(), -g * t, 1e-10) << k;
    ASSERT_EQ(s.x[0].x(), 1.0);
    ASSERT_EQ(s.x[0].y(), 2.0);
  }
}

// Two robots pushed head on into each other for 2 s (each 10 N toward the other).
double MinCentreDistance(int dim, bool contacts, double* final_gap) {
  BulletWorldOptions options;
  options.dim = dim;
  options.contacts = contacts;
  const std::vector<PhysicsRobot> robots = {{Vec3(-1.0, 0.0, 0.0), Vec3::Zero(), 0.5, 1.0},
                                            {Vec3(1.0, 0.0, 0.0), Vec3::Zero(), 0.5, 1.0}};
  BulletWorld world(options, robots);
  const std::vector<Vec3> f = {Vec3(10.0, 0.0, 0.0), Vec3(-10.0, 0.0, 0.0)};
  State s(2);
  double min_distance = 2.0;
  for (int k = 0; k < 2000; ++k) {
    world.ApplyForces(f);
    world.Step();
    s.Read(world);
    min_distance = std::min(min_distance, (s.x[1] - s.x[0]).norm());
  }
  *final_gap = s.x[1].x() - s.x[0].x();
  return min_distance;
}

TEST_P(BulletWorldDimTest, ContactsStopInterpenetration) {
  double gap = 0.0;
  const double min_distance = MinCentreDistance(GetParam(), true, &gap);
  // sum of radii 1.0: Bullet's contact resolution leaves a small penetration under the steady
  // 10 N push (measured: 1.7 mm at the impact, 0 once settled)
  EXPECT_GT(min_distance, 0.99);
  EXPECT_GT(gap, 0.99);
  EXPECT_LT(gap, 1.02);  // and they do stay in contact (restitution 0)
}

TEST_P(BulletWorldDimTest, WithoutContactsRobotsPassThrough) {
  double gap = 0.0;
  const double min_distance = MinCentreDistance(GetParam(), false, &gap);
  EXPECT_LT(min_distance, 0.1);
  EXPECT_LT(gap, -1.0);  // robot 0 ended up well past robot 1
}

// Golden determinism: two identical worlds driven alike are bit-identical after 1000 steps, with
// contacts happening (a crowd pulled together, plus viscous damping from the state read back).
TEST_P(BulletWorldDimTest, IdenticalWorldsAreBitIdentical) {
  const int dim = GetParam();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  std::vector<PhysicsRobot> robots;
  for (int i = 0; i < 100; ++i) {
    robots.push_back({Vec3(u(rng), u(rng), dim == 3 ? u(rng) : 0.0),
                      Vec3(u(rng), u(rng), dim == 3 ? u(rng) : 0.0), 0.3 + 0.05 * (i % 4),
                      1.0 + 0.1 * (i % 7)});
  }
  BulletWorldOptions options{.dim = dim, .gravity = dim == 3 ? 1.0 : 0.0};
  BulletWorld a(options, robots), b(options, robots);
  State sa(a.size()), sb(b.size());
  std::vector<Vec3> fa(a.size()), fb(b.size());
  for (int k = 0; k < 1000; ++k) {
    sa.Read(a);
    sb.Read(b);
    for (int i = 0; i < a.size(); ++i) {
      fa[i] = -3.0 * sa.x[i] - 0.5 * sa.v[i];
      fb[i] = -3.0 * sb.x[i] - 0.5 * sb.v[i];
    }
    a.ApplyForces(fa);
    b.ApplyForces(fb);
    a.Step();
    b.Step();
  }
  sa.Read(a);
  sb.Read(b);
  EXPECT_EQ(std::memcmp(sa.x.data(), sb.x.data(), sa.x.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(sa.v.data(), sb.v.data(), sa.v.size() * sizeof(Vec3)), 0);
  // and the robots did move and touch (the crowd is denser than its initial spread)
  double min_distance = 1e9;
  for (int i = 0; i < a.size(); ++i) {
    for (int j = i + 1; j < a.size(); ++j) {
      const double d = (sa.x[i] - sa.x[j]).norm() - robots[i].radius - robots[j].radius;
      min_distance = std::min(min_distance, d);
    }
  }
  EXPECT_LT(min_distance, 0.01);
}

// BulletWorld's shortcuts in Bullet's per-body loops (physics/bullet_world.cpp, RobotWorld)
// against Bullet's own loops: the same states bit for bit at every step, in 2D and 3D (with
// gravity), robots pulled into a crowd so that they touch, a static sphere and a moving
// (kinematic) box that pushes through them, with contacts between robots on and off: the
// positions and velocities, and every other figure Bullet keeps of each robot's and each
// obstacle's body (with the solver's and the islands' bookkeeping). Steps without a contact
// point take the contact-free solver, the others Bullet's. Each step's forces come from the
// state read back, so one differing bit would spread to every later step. (The fallbacks to
// Bullet's own code, for bodies that rotate, are damped or have a CCD threshold, cannot be reached
// through BulletWorld, whose robots are none of these.)
TEST(BulletWorldTest, ShortcutsAreBitIdenticalToBullet) {
  for (int dim : {2, 3}) {
    for (bool contacts : {true, false}) {
      SCOPED_TRACE(testing::Message() << "dim " << dim << " contacts " << contacts);
      Obstacle box;
      box.dim = dim;
      box.shape = ObstacleShape::kBox;
      box.half_extents = Vec3(0.5, 1.0, dim == 3 ? 1.0 : 0.0);
      box.motion.origin[0] = TimeFunction::Ramp(-4.0, 2.0);  // through the crowd at 2 m/s
      box.motion.rotation_angle = TimeFunction::Ramp(0.0, 0.5);
      Obstacle sphere;
      sphere.dim = dim;
      sphere.shape = ObstacleShape::kSphere;
      sphere.radius = 0.8;
      sphere.center = Vec3(1.5, 1.5, 0.0);
      const std::vector<Obstacle> obstacles = {box, sphere};
      std::vector<PhysicsRobot> robots;
      for (int i = 0; i < 30; ++i)
        robots.push_back(
            {Vec3(-1.5 + 0.5 * (i % 6), -1.0 + 0.5 * (i / 6), dim == 3 ? 0.05 * (i % 4) : 0.0),
             Vec3::Zero(), 0.2, 1.0 + 0.1 * (i % 3)});
      robots[7].velocity = Vec3(-0.0, -0.0, -0.0);  // -0 components: the solver's v + (+0)
      const int n = static_cast<int>(robots.size());
      BulletWorldOptions options{.dim = dim, .gravity = dim == 3 ? 2.0 : 0.0, .contacts = contacts};
      BulletWorld fast(options, robots, obstacles);
      options.bullet_shortcuts = false;
      BulletWorld bullet(options, robots, obstacles);
      State sf(n), sb(n);
      std::vector<Vec3> force(n);
      double min_gap = 1e9, max_x = -1e9;
      for (int step = 0; step < 3000; ++step) {
        sf.Read(fast);
        sb.Read(bullet);
        for (int i = 0; i < n; ++i) {
          ASSERT_EQ(std::memcmp(&sf.x[i], &sb.x[i], sizeof(Vec3)), 0)
              << "step " << step << " robot " << i;
          ASSERT_EQ(std::memcmp(&sf.v[i], &sb.v[i], sizeof(Vec3)), 0)
              << "step " << step << " robot " << i;
          // and every other figure Bullet keeps of the body's motion (transforms, angular and
          // interpolation velocities, inertia, hit fraction)
          const std::vector<double> mf = fast.MotionStateForTests(i);
          const std::vector<double> mb = bullet.MotionStateForTests(i);
          ASSERT_EQ(mf.size(), mb.size());
          ASSERT_EQ(std::memcmp(mf.data(), mb.data(), mf.size() * sizeof(double)), 0)
              << "step " << step << " robot " << i;
          force[i] = -3.0 * sb.x[i] - 0.5 * sb.v[i];
          // at first robot 7's force is -0 in x and y as well
          if (step == 0 && i == 7) force[i] = Vec3(-0.0, -0.0, -0.0);
          for (int j = 0; j < i; ++j) min_gap = std::min(min_gap, (sb.x[i] - sb.x[j]).norm() - 0.4);
          max_x = std::max(max_x, sb.x[i].x());
        }
        for (int k = 0; k < static_cast<int>(obstacles.size()); ++k) {
          // the obstacles' bodies too (velocities, companion ids, update revisions)
          const std::vector<double> of = fast.ObstacleMotionStateForTests(k);
          const std::vector<double> ob = bullet.ObstacleMotionStateForTests(k);
          ASSERT_EQ(std::memcmp(of.data(), ob.data(), of.size() * sizeof(double)), 0)
              << "step " << step << " obstacle " << k;
        }
        for (BulletWorld* w : {&fast, &bullet}) {
          w->PlaceObstacles(step * options.dt);
          w->ApplyForces(force);
          w->Step();
        }
      }
      if (contacts) {
        EXPECT_LT(min_gap, 0.01);  // the robots did touch
      }
      // the contact-free solver took the steps before the first contact (and any step without
      // one), Bullet's solver every step with a contact point
      EXPECT_GT(fast.ShortcutSolves(), 10);
      EXPECT_LT(fast.ShortcutSolves(), 3000);
      EXPECT_EQ(bullet.ShortcutSolves(), 0);
      EXPECT_EQ(fast.FusedSteps(), 3000);  // every step ran the fused passes
      EXPECT_EQ(bullet.FusedSteps(), 0);
      EXPECT_EQ(fast.ShortcutBoxes(), 3000);  // and wrote the robots' boxes out
      EXPECT_EQ(bullet.ShortcutBoxes(), 0);
      // the shortcut made every prediction (motion prediction and integration, each step)
      EXPECT_EQ(fast.ShortcutPredictions(), BulletWorld::ShortcutsAvailable() ? 2L * 3000 * n : 0L);
      EXPECT_TRUE(BulletWorld::ShortcutsAvailable());  // Debian 12's Bullet 3.24
      EXPECT_EQ(bullet.ShortcutPredictions(), 0);
      EXPECT_GT(max_x, 1.8);  // the box pushed robots ahead of it: contacts with a kinematic body
    }
  }
}

// A non-finite force (BulletWorld does not check forces) makes a robot's state NaN, and its
// AABB, which Bullet then leaves in the broadphase as it was (updateSingleAabb's overflow
// branch, whose DISABLE_SIMULATION a DISABLE_DEACTIVATION body refuses). The shortcuts and the
// fused passes carry the NaN through bit for bit as Bullet does. (Here one operand of each sum
// is NaN; of two NaN operands, which one a sum returns depends on the compiler's operand order,
// physics/bullet_world.cpp says so.)
TEST(BulletWorldTest, ShortcutsFollowBulletAfterANonFiniteForce) {
  for (bool contacts : {true, false}) {
    SCOPED_TRACE(testing::Message() << "contacts " << contacts);
    Obstacle box;
    box.dim = 2;
    box.shape = ObstacleShape::kBox;
    box.half_extents = Vec3(0.5, 1.0, 0.0);
    box.motion.origin[0] = TimeFunction::Ramp(-4.0, 2.0);
    const std::vector<Obstacle> obstacles = {box};
    std::vector<PhysicsRobot> robots;
    for (int i = 0; i < 12; ++i)
      robots.push_back({Vec3(-1.5 + 0.6 * (i % 4), -1.0 + 0.6 * (i / 4), 0.0), Vec3::Zero(), 0.2,
                        1.0 + 0.1 * (i % 3)});
    const int n = static_cast<int>(robots.size());
    BulletWorldOptions options{.dim = 2, .contacts = contacts};
    BulletWorld fast(options, robots, obstacles);
    options.bullet_shortcuts = false;
    BulletWorld bullet(options, robots, obstacles);
    State sf(n), sb(n);
    std::vector<Vec3> force(n);
    long solves_before = 0;
    for (int step = 0; step < 400; ++step) {
      sf.Read(fast);
      sb.Read(bullet);
      for (int i = 0; i < n; ++i) {
        ASSERT_EQ(std::memcmp(&sf.x[i], &sb.x[i], sizeof(Vec3)), 0) << "step " << step;
        ASSERT_EQ(std::memcmp(&sf.v[i], &sb.v[i], sizeof(Vec3)), 0) << "step " << step;
        const std::vector<double> mf = fast.MotionStateForTests(i);
        const std::vector<double> mb = bullet.MotionStateForTests(i);
        ASSERT_EQ(std::memcmp(mf.data(), mb.data(), mf.size() * sizeof(double)), 0)
            << "step " << step << " robot " << i;
        force[i] = std::isfinite(sb.x[i].x()) ? Vec3(-2.0 * sb.x[i] - 0.5 * sb.v[i]) : Vec3::Zero();
      }
      const std::vector<double> of = fast.ObstacleMotionStateForTests(0);
      const std::vector<double> ob = bullet.ObstacleMotionStateForTests(0);
      ASSERT_EQ(std::memcmp(of.data(), ob.data(), of.size() * sizeof(double)), 0)
          << "step " << step;
      if (step == 100) {
        force[3] = Vec3(std::nan(""), 0.0, 0.0);
        solves_before = fast.ShortcutSolves();
      }
      for (BulletWorld* w : {&fast, &bullet}) {
        w->PlaceObstacles(step * options.dt);
        w->ApplyForces(force);
        w->Step();
      }
    }
    EXPECT_TRUE(std::isnan(sb.x[3].x()));
    EXPECT_TRUE(std::isfinite(sb.x[2].x()));
    // the contact-free solver ran before the NaN and after it
    EXPECT_GT(solves_before, 10);
    EXPECT_GT(fast.ShortcutSolves(), solves_before + 10);
    EXPECT_EQ(fast.FusedSteps(), 400);
  }
}

TEST(BulletWorldTest, RejectsBadInput) {
  const std::vector<PhysicsRobot> ok = {{Vec3::Zero(), Vec3::Zero(), 0.5, 1.0}};
  EXPECT_THROW(BulletWorld({.dim = 1}, ok), std::invalid_argument);
  EXPECT_THROW(BulletWorld({.dt = 0.0}, ok), std::invalid_argument);
  EXPECT_THROW(BulletWorld({.dim = 2, .gravity = 9.81}, ok), std::invalid_argument);
  EXPECT_THROW(BulletWorld({.dim = 3, .gravity = -1.0}, ok), std::invalid_argument);
  const std::vector<PhysicsRobot> off_plane = {{Vec3(0, 0, 1), Vec3::Zero(), 0.5, 1.0}};
  EXPECT_THROW(BulletWorld({.dim = 2}, off_plane), std::invalid_argument);
  EXPECT_NO_THROW(BulletWorld({.dim = 3}, off_plane));
  const std::vector<PhysicsRobot> no_mass = {{Vec3::Zero(), Vec3::Zero(), 0.5, 0.0}};
  EXPECT_THROW(BulletWorld({}, no_mass), std::invalid_argument);
  const std::vector<PhysicsRobot> no_radius = {{Vec3::Zero(), Vec3::Zero(), 0.0, 1.0}};
  EXPECT_THROW(BulletWorld({}, no_radius), std::invalid_argument);
}

TEST(BulletWorldDeathTest, WrongSpanSizeAborts) {
  const std::vector<PhysicsRobot> robots(2, {Vec3::Zero(), Vec3::Zero(), 0.5, 1.0});
  BulletWorld world({}, robots);
  std::vector<Vec3> one(1);
  EXPECT_DEATH(world.ApplyForces(one), "forces must have size");
  EXPECT_DEATH(world.ReadState(one, one), "positions must have size");
}

TEST(BulletWorldTest, MovedWorldKeepsStepping) {
  const std::vector<PhysicsRobot> robots = {{Vec3(0, 0, 0), Vec3(1, 0, 0), 0.5, 1.0},
                                            {Vec3(3, 0, 0), Vec3(-1, 0, 0), 0.5, 1.0}};
  BulletWorld a({}, robots);
  BulletWorld b = std::move(a);
  BulletWorld c({}, robots);
  c = std::move(b);
  for (int k = 0; k < 2000; ++k) c.Step();  // they meet after 1 s and stay in contact
  State s(c.size());
  s.Read(c);
  EXPECT_GT(s.x[1].x() - s.x[0].x(), 0.99);
}

TEST(BulletWorldTest, EmptyWorldSteps) {
  BulletWorld world({}, {});
  EXPECT_EQ(world.size(), 0);
  world.ApplyForces({});
  world.Step();
  world.ReadState({}, {});
}

}  // namespace
}  // namespace rt
