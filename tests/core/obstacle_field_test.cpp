// Tests for core/obstacle_field and the obstacle terms of core/controller:
//  - the barrier U(c) and its first two derivatives against central differences, its domain;
//    the smooth barrier too, C2 at R and the same barrier at r;
//  - force, rate, velocity feedback and the controller's dzeta, xddot_r and dzeta_dot checks
//    below run for the paper's and the smooth potential (smooth distance of width 0.15 m);
//  - the barrier's sampled-data stiffness ratio M_hat U''(c) dt / M, and the estimate of
//    docs/obstacles.md (about 25 in the step benchmark's dense grid);
//  - the barrier's velocity feedback J is the velocity derivative of the force's rate (central
//    differences), enters xddot_r of the controller as -Abar Abar^T J (central differences in
//    the robots' velocities), and the region-frame stiffness ratio is M_hat |eig(Abar^T J
//    Abar)| dt / M: |Abar^T grad d|^2 times the unstretched ratio at a box face;
//  - the broadphase returns every obstacle within reach (against all pairs) and few others,
//    and follows moving obstacles;
//  - a robot's obstacle force is the gradient of its obstacle potential, and its rate the time
//    derivative along a trajectory among moving, rotating obstacles (central differences);
//  - in the controller: the obstacle part of dzeta is grad_T of the potential at
//    x = Abar T + x_o, and xddot_r and dzeta_dot match central time differences of xdot_r and
//    dzeta with moving obstacles in a moving, rotating, scaling, shearing region (2D, 3D, both
//    potentials); obstacles out of reach leave every term bit-identical;
//  - closed loops on point masses: with a static region and static obstacles the Lyapunov
//    function with the obstacle potential never increases (the proven case; the smooth
//    potential too); a moving region
//    past obstacles is tracked with every clearance above r (measured).
#include "core/obstacle_field.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/controller.h"
#include "tests/core/test_util.h"

namespace rt {
namespace {

using testing::RandomVec;
using testing::RelErr;

Obstacle MakeSphere(int dim, const Vec3& c, double radius) {
  Obstacle o;
  o.shape = ObstacleShape::kSphere;
  o.dim = dim;
  o.center = c;
  o.radius = radius;
  return o;
}

Obstacle MakeBox(int dim, const Vec3& c, const Vec3& h, double angle) {
  Obstacle o;
  o.shape = ObstacleShape::kBox;
  o.dim = dim;
  o.center = c;
  o.half_extents = h;
  o.orientation = AxisAngleRotation(
      dim == 2 ? Vec3(Vec3::UnitZ()) : Vec3(Vec3(0.3, 0.2, 1.0).normalized()), angle);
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

/// Four obstacles of every analytic shape, moving and rotating when `moving`.
ObstacleField MakeField(int dim, bool moving, int n_robots) {
  ObstacleField f;
  f.gains = {0.7, 0.8, 0.2};
  f.robot_radius.assign(n_robots, 0.1);
  const Vec3 z = dim == 3 ? Vec3(Vec3::UnitZ()) : Vec3(Vec3::Zero());
  f.obstacles.push_back(MakeSphere(dim, Vec3(2.0, 0.5, 0.0) + 0.2 * z, 0.6));
  f.obstacles.push_back(MakeBox(dim, Vec3(-2.0, -1.0, 0.0), Vec3(0.5, 1.0, 0.7), 0.3));
  f.obstacles.push_back(MakeCapsule(dim, Vec3(-1.0, 2.5, 0.0), Vec3(1.5, 3.0, 0.0) + z, 0.25));
  if (dim == 2) {
    Obstacle p;
    p.shape = ObstacleShape::kPolygon;
    p.dim = 2;
    p.vertices = {{1.0, -3.0}, {2.5, -2.8}, {2.0, -1.6}};
    f.obstacles.push_back(p);
  } else {
    f.obstacles.push_back(MakeSphere(3, Vec3(1.5, -2.5, -0.5), 0.4));
  }
  if (moving) {
    for (size_t k = 0; k < f.obstacles.size(); ++k) {
      ObstacleMotion& m = f.obstacles[k].motion;
      m.origin[0] = TimeFunction::Sinusoid(0.0, 0.3, 0.1 + 0.05 * k, 0.2 * k);
      m.origin[1] = TimeFunction::Ramp(0.0, 0.1 - 0.07 * k);
      if (dim == 3) {
        m.origin[2] = TimeFunction::Sinusoid(0.0, 0.2, 0.2, 0.0);
        m.rotation_axis = Vec3(0.1, -0.5, 1.0).normalized();
      }
      m.rotation_angle = TimeFunction::Ramp(0.0, 0.05 * (k + 1));
    }
  }
  return f;
}

/// Smallest clearance of robot i to any obstacle, every obstacle (the brute force).
double BruteClearance(const ObstacleField& f, double t, int i, const Vec3& x, int* which) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < f.obstacles.size(); ++k) {
    const Obstacle& o = f.obstacles[k];
    const double c =
        DistanceToObstacle(o, EvaluateObstaclePose(o, t), x, f.gains.DistanceSmoothing()).distance -
        f.robot_radius[i];
    if (c < best) {
      best = c;
      if (which) *which = static_cast<int>(k);
    }
  }
  return best;
}

// ---- barrier ----

TEST(ObstacleBarrier, SmoothDerivativesMatchCentralDifferencesAndItIsC2AtR) {
  ObstacleGains g{0.5, 0.6, 0.25};
  g.potential = ObstaclePotentialKind::kSmooth;
  const ObstacleGains paper{0.5, 0.6, 0.25};
  const double h = 1e-6;
  for (double c = 0.26; c < 0.6; c += 0.013) {
    const BarrierSample b = ObstacleBarrier(g, c);
    const double slope_fd =
        (ObstacleBarrier(g, c + h).potential - ObstacleBarrier(g, c - h).potential) / (2 * h);
    const double curv_fd =
        (ObstacleBarrier(g, c + h).slope - ObstacleBarrier(g, c - h).slope) / (2 * h);
    EXPECT_LT(RelErr(b.slope, slope_fd), 1e-6) << c;
    EXPECT_LT(std::abs(b.curvature - curv_fd) / std::max(1.0, std::abs(b.curvature)), 1e-5) << c;
    EXPECT_LT(b.slope, 0.0);
    EXPECT_GT(b.potential, 0.0);
    // the paper's potential times (R^2 - c^2)/(R^2 - r^2)
    EXPECT_NEAR(b.potential, ObstacleBarrier(paper, c).potential * (0.36 - c * c) / (0.36 - 0.0625),
                1e-12 * std::max(1.0, b.potential));
  }
  // C2 at R: U, U' and U'' vanish (the paper's U'' jumps to 8 k R^2 / (R^2 - r^2)^2 = 16.3)
  const BarrierSample at_R = ObstacleBarrier(g, 0.6 - 1e-7);
  EXPECT_LT(at_R.potential, 1e-18);
  EXPECT_LT(std::abs(at_R.slope), 1e-11);
  EXPECT_LT(std::abs(at_R.curvature), 1e-4);
  EXPECT_NEAR(ObstacleBarrier(paper, 0.6 - 1e-7).curvature, 16.3, 0.1);
  // the same barrier at r: the ratio to the paper's tends to 1
  EXPECT_NEAR(
      ObstacleBarrier(g, 0.25 + 1e-6).potential / ObstacleBarrier(paper, 0.25 + 1e-6).potential,
      1.0, 1e-5);
  EXPECT_TRUE(std::isinf(ObstacleBarrier(g, 0.25).potential));
  EXPECT_EQ(ObstacleBarrier(g, 0.7).curvature, 0.0);
}

TEST(ObstacleBarrier, DerivativesMatchCentralDifferencesAndDomain) {
  const ObstacleGains g{0.5, 0.6, 0.25};
  const double h = 1e-6;
  for (double c = 0.26; c < 0.6; c += 0.013) {
    const BarrierSample b = ObstacleBarrier(g, c);
    const double slope_fd =
        (ObstacleBarrier(g, c + h).potential - ObstacleBarrier(g, c - h).potential) / (2 * h);
    const double curv_fd =
        (ObstacleBarrier(g, c + h).slope - ObstacleBarrier(g, c - h).slope) / (2 * h);
    EXPECT_LT(RelErr(b.slope, slope_fd), 1e-6) << c;
    EXPECT_LT(std::abs(b.curvature - curv_fd) / std::max(1.0, std::abs(b.curvature)), 1e-5) << c;
    EXPECT_LT(b.slope, 0.0);  // repels: the potential falls as the clearance grows
    EXPECT_GT(b.potential, 0.0);
  }
  EXPECT_EQ(ObstacleBarrier(g, 0.6).potential, 0.0);
  EXPECT_EQ(ObstacleBarrier(g, 3.0).slope, 0.0);
  EXPECT_TRUE(std::isinf(ObstacleBarrier(g, 0.25).potential));
  EXPECT_TRUE(std::isinf(ObstacleBarrier(g, -1.0).potential));
  // C1 at the sensing clearance: U and U' vanish as c -> R
  EXPECT_LT(ObstacleBarrier(g, 0.6 - 1e-7).potential, 1e-12);
  EXPECT_LT(std::abs(ObstacleBarrier(g, 0.6 - 1e-7).slope), 1e-5);
  // infinite at r: it grows without bound
  EXPECT_GT(ObstacleBarrier(g, 0.25 + 1e-6).potential, 1e8);
}

// ---- broadphase ----

TEST(ObstacleBroadphase, FindsEveryObstacleWithinReach) {
  for (int dim : {2, 3}) {
    SplitMix64 rng(500 + dim);
    ObstacleField f;
    f.gains = {0.5, 0.6, 0.25};
    f.robot_radius.assign(1, 0.15);
    for (int k = 0; k < 60; ++k) {
      const Vec3 c = RandomVec(rng, -20.0, 20.0, dim);
      const int kind = k % 3;
      if (kind == 0) f.obstacles.push_back(MakeSphere(dim, c, rng.Uniform(0.2, 1.5)));
      if (kind == 1)
        f.obstacles.push_back(MakeBox(dim, c, RandomVec(rng, 0.1, 2.0, 3), rng.Uniform(0, 3)));
      if (kind == 2)
        f.obstacles.push_back(
            MakeCapsule(dim, c, c + RandomVec(rng, -4.0, 4.0, dim), rng.Uniform(0.1, 0.5)));
    }
    f.obstacles.push_back(MakeBox(dim, Vec3::Zero(), Vec3(30.0, 0.2, 0.2), 0.0));  // a long wall
    ASSERT_NO_THROW(ValidateObstacleField(f, dim, 1));
    ObstacleBroadphase bp;
    bp.Build(f, 0.0, dim);
    long candidates = 0, within = 0;
    for (int trial = 0; trial < 20000; ++trial) {
      const Vec3 x = RandomVec(rng, -25.0, 25.0, dim);
      const auto list = bp.Candidates(x);
      candidates += static_cast<long>(list.size());
      for (size_t k = 0; k < f.obstacles.size(); ++k) {
        const double c = DistanceToObstacle(f.obstacles[k], ObstaclePose{}, x).distance - 0.15;
        if (c >= f.gains.R) continue;
        ++within;
        bool found = false;
        for (int j : list) found = found || j == static_cast<int>(k);
        EXPECT_TRUE(found && bp.Near(static_cast<int>(k), x)) << "obstacle " << k;
      }
    }
    EXPECT_GT(within, 100);
    // far fewer candidates than all pairs
    EXPECT_LT(static_cast<double>(candidates) / 20000.0, 0.1 * f.obstacles.size());
  }
}

TEST(ObstacleBroadphase, FollowsMovingObstacles) {
  ObstacleField f;
  f.gains = {0.5, 0.6, 0.25};
  f.robot_radius.assign(1, 0.1);
  f.obstacles.push_back(MakeSphere(2, Vec3::Zero(), 0.5));
  f.obstacles[0].motion.origin[0] = TimeFunction::Ramp(0.0, 1.0);  // 1 m/s along x
  ObstacleBroadphase bp;
  bp.Build(f, 0.0, 2);
  EXPECT_EQ(bp.Candidates(Vec3(10.0, 0.0, 0.0)).size(), 0u);
  bp.Build(f, 10.0, 2);
  ASSERT_EQ(bp.Candidates(Vec3(10.0, 0.0, 0.0)).size(), 1u);
  EXPECT_TRUE(bp.Near(0, Vec3(10.0, 0.9, 0.0)));
}

// ---- one robot's terms ----

TEST(ObstacleTerms, ForceIsTheGradientAndRateTheTimeDerivative) {
  const double h = 1e-5;
  for (int case_index = 0; case_index < 4; ++case_index) {
    const int dim = 2 + case_index % 2;  // 2D and 3D, the paper's and the smooth potential
    const ObstaclePotentialKind potential =
        case_index < 2 ? ObstaclePotentialKind::kPaper : ObstaclePotentialKind::kSmooth;
    SCOPED_TRACE(ObstaclePotentialName(potential));
    SplitMix64 rng(900 + dim);
    ObstacleField f = MakeField(dim, true, 1);
    f.gains.potential = potential;
    f.gains.smoothing_width = 0.15;
    ObstacleBroadphase bp;
    int active = 0;
    for (int trial = 0; trial < 4000 && active < 40; ++trial) {
      const Vec3 x0 = RandomVec(rng, -3.5, 3.5, dim);
      const double t0 = rng.Uniform(0.0, 5.0);
      const double c = BruteClearance(f, t0, 0, x0, nullptr);
      if (!(c > f.gains.r + 0.03 && c < f.gains.R - 0.03)) continue;
      ++active;
      const Vec3 v0 = RandomVec(rng, -0.5, 0.5, dim), a = RandomVec(rng, -0.5, 0.5, dim);
      auto at = [&](double t) {
        const double s = t - t0;
        ObstacleBroadphase b;
        b.Build(f, t, dim);
        return EvaluateObstacleTerms(f, b, 0, Vec3(x0 + v0 * s + 0.5 * a * s * s),
                                     Vec3(v0 + a * s));
      };
      const ObstacleRobotTerms terms = at(t0);
      ASSERT_FALSE(terms.too_close);
      EXPECT_NEAR(terms.min_clearance, c, 1e-12);
      auto potential = [&](const Vec3& p) {
        ObstacleBroadphase b;
        b.Build(f, t0, dim);
        return EvaluateObstacleTerms(f, b, 0, p, Vec3::Zero()).potential;
      };
      EXPECT_LT(RelErr(terms.force, testing::FdGradient(potential, x0, dim, h)), 1e-6);
      const Vec3 rate_fd = (at(t0 + h).force - at(t0 - h).force) / (2.0 * h);
      EXPECT_LT(RelErr(terms.force_rate, rate_fd), 1e-5)
          << terms.force_rate.transpose() << " vs FD " << rate_fd.transpose();
      EXPECT_GT(terms.force.norm(), 0.0);
    }
    EXPECT_EQ(active, 40);
  }
}

// ---- in the controller ----

ControllerModel MakeObstacleModel(int dim, ControllerKind kind, int n,
                                  ObstaclePotentialKind potential = ObstaclePotentialKind::kPaper) {
  ControllerModel model;
  model.kind = kind;
  model.dim = dim;
  model.region.dim = dim;
  model.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(1.4, 1.1, 1.0))};
  model.motion.dim = dim;
  model.motion.origin[0] = TimeFunction::Sinusoid(0.2, 0.4, 0.15, 0.0);
  model.motion.origin[1] = TimeFunction::Ramp(-0.1, 0.2);
  model.motion.rotation_angle = TimeFunction::Ramp(0.1, 0.2);
  model.motion.scale[0] = TimeFunction::Sinusoid(1.1, 0.15, 0.12, 0.2);
  model.motion.scale[1] = TimeFunction::Sinusoid(0.9, 0.1, 0.2, 1.0);
  model.motion.shear[0] = TimeFunction::Sinusoid(0.1, 0.15, 0.17, 0.3);
  if (dim == 3) {
    model.motion.origin[2] = TimeFunction::Sinusoid(0.1, 0.2, 0.13, 0.1);
    model.motion.rotation_axis = Vec3(0.3, -0.5, 1.0).normalized();
    model.motion.scale[2] = TimeFunction::Ramp(1.0, 0.05);
  }
  RobotGains g;
  g.k_g = 1.5;
  g.alpha = 1.2;
  g.k_p = 0.8;
  g.R = 0.4;
  g.r = 0.15;
  model.gains.assign(n, g);
  model.obstacles = MakeField(dim, true, n);
  model.obstacles.gains.potential = potential;
  model.obstacles.gains.smoothing_width = 0.15;
  return model;
}

/// Robots placed among the obstacles: clearance well inside (r, R) of one obstacle, pairs far
/// apart in T space (no collision terms: those are tested in controller_test).
std::vector<Vec3> PlaceRobots(const ControllerModel& model, double t, int n, SplitMix64& rng) {
  std::vector<Vec3> x;
  const ObstacleField& f = model.obstacles;
  const RegionFrame fr = EvaluateMotion(model.motion, t);
  while (static_cast<int>(x.size()) < n) {
    const Vec3 p = RandomVec(rng, -3.5, 3.5, model.dim);
    const double c = BruteClearance(f, t, 0, p, nullptr);
    if (!(c > f.gains.r + 0.05 && c < f.gains.R - 0.05)) continue;
    // every obstacle clear of the sensing switch c = R
    bool clear = true;
    for (const Obstacle& o : f.obstacles) {
      const double ck =
          DistanceToObstacle(o, EvaluateObstaclePose(o, t), p, f.gains.DistanceSmoothing())
              .distance -
          0.1;
      if (std::abs(ck - f.gains.R) < 0.03) clear = false;
    }
    for (const RegionRow& row : model.region.rows)
      if (std::abs(RowValue(row, fr.A * (p - fr.origin), model.dim)) < 0.05) clear = false;
    for (const Vec3& q : x)
      if ((fr.A * (p - q)).norm() < model.gains[0].R + 0.1) clear = false;
    if (clear) x.push_back(p);
  }
  return x;
}

TEST(ControllerObstacles, DzetaPartIsTheGradientInT) {
  const double h = 1e-5;
  for (int case_index = 0; case_index < 4; ++case_index) {
    const int dim = 2 + case_index % 2;  // 2D and 3D, the paper's and the smooth potential
    const ObstaclePotentialKind potential =
        case_index < 2 ? ObstaclePotentialKind::kPaper : ObstaclePotentialKind::kSmooth;
    SCOPED_TRACE(ObstaclePotentialName(potential));
    SplitMix64 rng(1300 + dim);
    const int n = 6;
    ControllerModel model = MakeObstacleModel(dim, ControllerKind::kProposed, n, potential);
    ASSERT_NO_THROW(ValidateControllerModel(model));
    ControllerModel bare = model;
    bare.obstacles = ObstacleField();
    const double t = 1.3;
    const std::vector<Vec3> x = PlaceRobots(model, t, n, rng);
    const std::vector<Vec3> v(n, Vec3::Zero());
    ControllerData d = MakeControllerData(model), d0 = MakeControllerData(bare);
    ComputeTrackingTerms(model, t, x, v, d);
    ComputeTrackingTerms(bare, t, x, v, d0);
    const RegionFrame fr = EvaluateMotion(model.motion, t);
    for (int i = 0; i < n; ++i) {
      auto potential_of_T = [&](const Vec3& T) {
        ObstacleBroadphase b;
        b.Build(model.obstacles, t, dim);
        return EvaluateObstacleTerms(model.obstacles, b, i, Vec3(fr.A_bar * T + fr.origin),
                                     Vec3::Zero())
            .potential;
      };
      const Vec3 grad_T = testing::FdGradient(potential_of_T, d.T[i], dim, h);
      EXPECT_LT(RelErr(Vec3(d.dzeta[i] - d0.dzeta[i]), grad_T), 1e-6) << "robot " << i;
      EXPECT_GT(d.obstacles.potential[i], 0.0);
    }
  }
}

TEST(ControllerObstacles, ReferenceAccelerationIsTheTimeDerivativeOfReferenceVelocity) {
  const double h = 1e-5;
  for (int case_index = 0; case_index < 4; ++case_index) {
    const int dim = 2 + case_index % 2;  // 2D and 3D, the paper's and the smooth potential
    const ObstaclePotentialKind potential =
        case_index < 2 ? ObstaclePotentialKind::kPaper : ObstaclePotentialKind::kSmooth;
    SCOPED_TRACE(ObstaclePotentialName(potential));
    for (ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
      SplitMix64 rng(1700 + dim);
      const int n = 6;
      const ControllerModel model = MakeObstacleModel(dim, kind, n, potential);
      for (double t0 : {0.4, 2.2, 4.9}) {
        SCOPED_TRACE("dim " + std::to_string(dim) + " " + ControllerName(kind) + " t0 " +
                     std::to_string(t0));
        const std::vector<Vec3> x0 = PlaceRobots(model, t0, n, rng);
        std::vector<Vec3> v0(n), a(n);
        for (int i = 0; i < n; ++i) {
          v0[i] = RandomVec(rng, -0.4, 0.4, dim);
          a[i] = RandomVec(rng, -0.6, 0.6, dim);
        }
        auto X = [&](double t) {
          std::vector<Vec3> x(n);
          for (int i = 0; i < n; ++i)
            x[i] = x0[i] + v0[i] * (t - t0) + 0.5 * a[i] * (t - t0) * (t - t0);
          return x;
        };
        auto V = [&](double t) {
          std::vector<Vec3> v(n);
          for (int i = 0; i < n; ++i) v[i] = v0[i] + a[i] * (t - t0);
          return v;
        };
        ControllerData d = MakeControllerData(model), dp = d, dm = d;
        ComputeTrackingTerms(model, t0, X(t0), V(t0), d);
        ComputeTrackingTerms(model, t0 + h, X(t0 + h), V(t0 + h), dp);
        ComputeTrackingTerms(model, t0 - h, X(t0 - h), V(t0 - h), dm);
        ASSERT_FALSE(d.obstacles.violated);
        for (int i = 0; i < n; ++i) {
          ASSERT_GT(d.obstacles.potential[i], 0.0) << "robot " << i;
          const Vec3 xddot_r_fd = (dp.xdot_r[i] - dm.xdot_r[i]) / (2.0 * h);
          const Vec3 dzeta_dot_fd = (dp.dzeta[i] - dm.dzeta[i]) / (2.0 * h);
          EXPECT_LT(RelErr(d.xddot_r[i], xddot_r_fd), 1e-6)
              << "robot " << i << ": " << d.xddot_r[i].transpose() << " vs FD "
              << xddot_r_fd.transpose();
          EXPECT_LT(RelErr(d.dzeta_dot[i], dzeta_dot_fd), 1e-6) << "robot " << i;
          if (dim == 2) {
            EXPECT_EQ(d.xddot_r[i].z(), 0.0);
          }
        }
      }
    }
  }
}

TEST(ControllerObstacles, ObstaclesOutOfReachLeaveEveryTermBitIdentical) {
  for (int dim : {2, 3}) {
    const int n = 6;
    ControllerModel model = MakeObstacleModel(dim, ControllerKind::kProposed, n);
    for (Obstacle& o : model.obstacles.obstacles) o.motion.origin[0] = TimeFunction::Ramp(80, 1);
    ControllerModel bare = model;
    bare.obstacles = ObstacleField();
    SplitMix64 rng(2100 + dim);
    std::vector<Vec3> x(n), v(n);
    for (int i = 0; i < n; ++i) {
      x[i] = RandomVec(rng, -3.0, 3.0, dim);
      v[i] = RandomVec(rng, -1.0, 1.0, dim);
    }
    ControllerData d = MakeControllerData(model), d0 = MakeControllerData(bare);
    for (int step = 0; step < 3; ++step) {
      ComputeTrackingTerms(model, 0.5 * step, x, v, d);
      ComputeTrackingTerms(bare, 0.5 * step, x, v, d0);
      IntegrateAdaptiveLaws(model, 1e-3, d);
      IntegrateAdaptiveLaws(bare, 1e-3, d0);
      ComputeControlInput(model, d);
      ComputeControlInput(bare, d0);
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(d.dzeta[i], d0.dzeta[i]);
        EXPECT_EQ(d.xddot_r[i], d0.xddot_r[i]);
        EXPECT_EQ(d.tau[i], d0.tau[i]);
      }
      EXPECT_TRUE(std::isinf(d.obstacles.min_clearance));
    }
  }
}

TEST(ControllerObstacles, ChunkedIsBitIdenticalToSerial) {
  const int n = 6;
  const ControllerModel model = MakeObstacleModel(2, ControllerKind::kProposed, n);
  SplitMix64 rng(77);
  const std::vector<Vec3> x = PlaceRobots(model, 1.0, n, rng);
  const std::vector<Vec3> v(n, Vec3(0.1, -0.2, 0.0));
  ControllerData a = MakeControllerData(model), b = MakeControllerData(model);
  ComputeTrackingTerms(model, 1.0, x, v, a);
  ComputeTrackingTerms(model, 1.0, x, v, b, test::ChunkedFor(4));
  for (int i = 0; i < n; ++i) EXPECT_EQ(a.xddot_r[i], b.xddot_r[i]);
  EXPECT_EQ(a.obstacles.min_clearance, b.obstacles.min_clearance);
}

TEST(ControllerObstacles, SafetyFlagNamesRobotAndObstacle) {
  ControllerModel model = MakeObstacleModel(2, ControllerKind::kProposed, 2);
  for (Obstacle& o : model.obstacles.obstacles) o.motion = ObstacleMotion();
  // robot 1 at clearance 0.15 < r = 0.2 from the sphere (obstacle 0): centre 2.0 + 0.6 + 0.1
  const std::vector<Vec3> x = {Vec3(-3.5, 3.5, 0.0), Vec3(2.85, 0.5, 0.0)};
  const std::vector<Vec3> v(2, Vec3::Zero());
  ControllerData d = MakeControllerData(model);
  ComputeTrackingTerms(model, 0.0, x, v, d);
  EXPECT_TRUE(d.obstacles.violated);
  EXPECT_EQ(d.obstacles.min_robot, 1);
  EXPECT_EQ(d.obstacles.min_obstacle, 0);
  EXPECT_NEAR(d.obstacles.min_clearance, 0.15, 1e-12);
  EXPECT_TRUE(d.xddot_r[1].allFinite());
}

// ---- closed loops on point masses (known parameters, semi-implicit Euler) ----

struct LoopOutcome {
  double min_clearance = std::numeric_limits<double>::infinity();
  double worst_increase = -std::numeric_limits<double>::infinity();
  double V_first = 0.0, V_last = 0.0, final_max_row = 0.0;
  bool violated = false;
};

LoopOutcome RunPointMasses(const ControllerModel& model, std::vector<Vec3> x,
                           const std::vector<double>& mass, double dt, int steps) {
  const int n = static_cast<int>(x.size());
  std::vector<Vec3> v(n, Vec3::Zero());
  const std::vector<double> damping(n, 0.5), beta(n, 0.0);
  ControllerData d = MakeControllerData(model);
  LoopOutcome out;
  double t = 0.0, V_prev = 0.0;
  for (int k = 0; k <= steps; ++k) {
    ComputeTrackingTerms(model, t, x, v, d);
    out.violated = out.violated || d.obstacles.violated || d.safety_violated;
    out.min_clearance = std::min(out.min_clearance, d.obstacles.min_clearance);
    const double V = LyapunovFunction(model, d, mass, damping, beta);
    if (k == 0) out.V_first = V;
    if (k > 0) out.worst_increase = std::max(out.worst_increase, (V - V_prev) / std::abs(V_prev));
    V_prev = out.V_last = V;
    if (k == steps) break;
    IntegrateAdaptiveLaws(model, dt, d);
    ComputeControlInput(model, d);
    // RK4 on M xddot + eta xdot = tau, tau held
    for (int i = 0; i < n; ++i) {
      auto acc = [&](const Vec3& vel) { return Vec3((d.tau[i] - damping[i] * vel) / mass[i]); };
      const Vec3 k1v = acc(v[i]), k1x = v[i];
      const Vec3 k2x = v[i] + 0.5 * dt * k1v, k2v = acc(k2x);
      const Vec3 k3x = v[i] + 0.5 * dt * k2v, k3v = acc(k3x);
      const Vec3 k4x = v[i] + dt * k3v, k4v = acc(k4x);
      x[i] += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
      v[i] += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
      ProjectToDim(model.dim, x[i]);
      ProjectToDim(model.dim, v[i]);
    }
    t += dt;
  }
  out.final_max_row = -1e9;
  for (int i = 0; i < n; ++i) out.final_max_row = std::max(out.final_max_row, d.max_row[i]);
  return out;
}

ControllerModel LoopModel(int dim, ControllerKind kind, bool moving_region) {
  ControllerModel model;
  model.kind = kind;
  model.dim = dim;
  model.region.dim = dim;
  model.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(1.5, 1.5, 1.5))};
  model.motion.dim = dim;
  model.motion.origin[0] =
      moving_region ? TimeFunction::Ramp(-4.0, 0.4) : TimeFunction::Constant(4.0);
  RobotGains g;
  g.k_g = 2.0;
  g.R = 0.8;
  g.r = 0.3;
  g.k_s = 2.0;
  g.k_theta = 0.2;
  g.theta_hat0 = Vec2(1.0, 0.5);
  model.gains.assign(3, g);
  model.obstacles.gains = {0.5, 0.6, 0.2};
  model.obstacles.robot_radius.assign(3, 0.1);
  // a round obstacle and a wall segment between the robots and the region's goal
  if (moving_region)
    model.obstacles.obstacles = {MakeSphere(dim, Vec3(0.0, 0.6, 0.0), 0.8),
                                 MakeCapsule(dim, Vec3(2.5, -2.5, 0.0), Vec3(2.5, -1.3, 0.0), 0.2)};
  else
    model.obstacles.obstacles = {MakeSphere(dim, Vec3(0.0, 0.5, 0.0), 0.6),
                                 MakeCapsule(dim, Vec3(1.5, -3.5, 0.0), Vec3(1.5, -1.5, 0.0), 0.2)};
  return model;
}

TEST(ControllerObstaclesLoop, LyapunovNeverIncreasesWithStaticRegionAndObstacles) {
  for (int dim : {2, 3}) {
    for (ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
      SCOPED_TRACE("dim " + std::to_string(dim) + " " + ControllerName(kind));
      ControllerModel model = LoopModel(dim, kind, false);
      const std::vector<double> mass = {1.0, 1.5, 0.8};
      for (int i = 0; i < 3; ++i) model.gains[i].theta_hat0 = Vec2(mass[i], 0.5);
      ASSERT_NO_THROW(ValidateControllerModel(model));
      // robots left of the sphere, aimed through it at the region on the right
      const std::vector<Vec3> x = {Vec3(-2.0, 1.2, 0.0), Vec3(-2.5, -0.7, 0.0),
                                   Vec3(-2.0, -1.9, 0.0)};
      const LoopOutcome out = RunPointMasses(model, x, mass, 2e-4, 60000);
      EXPECT_FALSE(out.violated);
      EXPECT_GT(out.min_clearance, model.obstacles.gains.r);
      EXPECT_LT(out.min_clearance, model.obstacles.gains.R);  // the barrier really acted
      EXPECT_LT(out.worst_increase, 1e-9)
          << out.V_first << " " << out.V_last << " " << out.final_max_row;
      EXPECT_LT(out.V_last, 0.5 * out.V_first);
      EXPECT_LT(out.final_max_row, 0.05);
    }
  }
}

TEST(ControllerObstaclesLoop, LyapunovNeverIncreasesWithTheSmoothObstaclePotential) {
  for (int dim : {2, 3}) {
    SCOPED_TRACE("dim " + std::to_string(dim));
    ControllerModel model = LoopModel(dim, ControllerKind::kProposed, false);
    model.obstacles.gains.potential = ObstaclePotentialKind::kSmooth;
    model.obstacles.gains.smoothing_width = 0.1;
    // C2 everywhere: a pair entering R or a robot entering the region does not jump either
    model.collision_potential = CollisionPotentialKind::kSmooth;
    model.region_smoothing = RegionSmoothing::kCubicBlend;
    const std::vector<double> mass = {1.0, 1.5, 0.8};
    for (int i = 0; i < 3; ++i) model.gains[i].theta_hat0 = Vec2(mass[i], 0.5);
    ASSERT_NO_THROW(ValidateControllerModel(model));
    const std::vector<Vec3> x = {Vec3(-2.0, 1.2, 0.0), Vec3(-2.5, -0.7, 0.0),
                                 Vec3(-2.0, -1.9, 0.0)};
    const LoopOutcome out = RunPointMasses(model, x, mass, 2e-4, 60000);
    EXPECT_FALSE(out.violated);
    EXPECT_GT(out.min_clearance, model.obstacles.gains.r);
    EXPECT_LT(out.min_clearance, model.obstacles.gains.R);
    EXPECT_LT(out.worst_increase, 1e-9) << out.V_first << " " << out.V_last;
    EXPECT_LT(out.V_last, 0.5 * out.V_first);
    EXPECT_LT(out.final_max_row, 0.05);
  }
}

TEST(ControllerObstaclesLoop, MovingRegionPastObstaclesKeepsClearance) {
  for (ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
    SCOPED_TRACE(ControllerName(kind));
    const ControllerModel model = LoopModel(2, kind, true);
    const std::vector<double> mass = {1.0, 1.5, 0.8};
    const std::vector<Vec3> x = {Vec3(-4.0, 0.2, 0.0), Vec3(-4.5, 1.0, 0.0), Vec3(-4.0, -1.0, 0.0)};
    const LoopOutcome out = RunPointMasses(model, x, mass, 1e-3, 25000);
    EXPECT_FALSE(out.violated);
    EXPECT_GT(out.min_clearance, model.obstacles.gains.r);
    EXPECT_LT(out.min_clearance, model.obstacles.gains.R);
    EXPECT_LT(out.final_max_row, 0.05) << out.min_clearance;  // at x_o = 6 m, past both
  }
}

TEST(ObstacleTerms, VelocityFeedbackIsTheVelocityDerivativeOfTheForceRate) {
  const double h = 1e-5;
  for (int case_index = 0; case_index < 4; ++case_index) {
    const int dim = 2 + case_index % 2;  // 2D and 3D, the paper's and the smooth potential
    const ObstaclePotentialKind potential =
        case_index < 2 ? ObstaclePotentialKind::kPaper : ObstaclePotentialKind::kSmooth;
    SCOPED_TRACE(ObstaclePotentialName(potential));
    SplitMix64 rng(950 + dim);
    ObstacleField f = MakeField(dim, true, 1);
    f.gains.potential = potential;
    f.gains.smoothing_width = 0.15;
    int active = 0;
    for (int trial = 0; trial < 4000 && active < 40; ++trial) {
      const Vec3 x = RandomVec(rng, -3.5, 3.5, dim);
      const double t = rng.Uniform(0.0, 5.0);
      const double c = BruteClearance(f, t, 0, x, nullptr);
      if (!(c > f.gains.r + 0.03 && c < f.gains.R - 0.03)) continue;
      ++active;
      ObstacleBroadphase b;
      b.Build(f, t, dim);
      const Vec3 v = RandomVec(rng, -0.5, 0.5, dim);
      auto rate = [&](const Vec3& u) { return EvaluateObstacleTerms(f, b, 0, x, u).force_rate; };
      const Mat3 J = ObstacleVelocityFeedback(f, b, 0, x);
      EXPECT_LT(RelErr(J, testing::FdJacobian(rate, v, dim, h)), 1e-6);
      EXPECT_LT((J - J.transpose()).cwiseAbs().maxCoeff(),
                1e-14 * std::max(1.0, J.cwiseAbs().maxCoeff()));
    }
    EXPECT_EQ(active, 40);
  }
}

TEST(ControllerObstacles, BarrierFeedbackEntersTheReferenceAccelerationThroughAbarAbarT) {
  const double h = 1e-5;
  for (int case_index = 0; case_index < 4; ++case_index) {
    const int dim = 2 + case_index % 2;  // 2D and 3D, the paper's and the smooth potential
    const ObstaclePotentialKind potential =
        case_index < 2 ? ObstaclePotentialKind::kPaper : ObstaclePotentialKind::kSmooth;
    SCOPED_TRACE(ObstaclePotentialName(potential));
    for (ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
      SCOPED_TRACE("dim " + std::to_string(dim) + " " + ControllerName(kind));
      SplitMix64 rng(1900 + dim);
      const int n = 4;
      const ControllerModel model = MakeObstacleModel(dim, kind, n, potential);
      ControllerModel free_model = model;
      free_model.obstacles = ObstacleField{};
      const double t = 1.3;
      const std::vector<Vec3> x = PlaceRobots(model, t, n, rng);
      std::vector<Vec3> v(n);
      for (int i = 0; i < n; ++i) v[i] = RandomVec(rng, -0.4, 0.4, dim);
      // the obstacle part of xddot_r, as a function of robot i's velocity
      auto obstacle_part = [&](int i, const Vec3& u) {
        std::vector<Vec3> vv = v;
        vv[i] = u;
        ControllerData with = MakeControllerData(model), without = MakeControllerData(free_model);
        ComputeTrackingTerms(model, t, x, vv, with);
        ComputeTrackingTerms(free_model, t, x, vv, without);
        return Vec3(with.xddot_r[i] - without.xddot_r[i]);
      };
      ControllerData d = MakeControllerData(model);
      ComputeTrackingTerms(model, t, x, v, d);
      for (int i = 0; i < n; ++i) {
        const Mat3 J = ObstacleVelocityFeedback(model.obstacles, d.obstacles.broadphase, i, x[i]);
        const Mat3 expected = -d.frame.A_bar * d.frame.A_bar.transpose() * J;
        const Mat3 fd =
            testing::FdJacobian([&](const Vec3& u) { return obstacle_part(i, u); }, v[i], dim, h);
        EXPECT_LT(RelErr(expected, fd), 1e-6) << "robot " << i << "\n"
                                              << expected << "\nvs FD\n"
                                              << fd;
      }
    }
  }
}

TEST(ObstacleBarrier, RegionStiffnessRatioIsTheStretchTimesTheUnstretchedRatio) {
  const ObstacleGains gains{0.5, 0.6, 0.25};
  const double c = 0.5;
  // one robot facing a box face whose normal is x: J = U''(c) e_x e_x^T
  Obstacle box = MakeBox(2, Vec3(1.1, 0.0, 0.0), Vec3(0.5, 2.0, 0.0), 0.0);
  const ObstacleDistance d = DistanceToObstacle(box, ObstaclePose{}, Vec3(0.0, 0.0, 0.0));
  ASSERT_NEAR(d.distance - 0.1, c, 1e-12);
  const Mat3 J = BarrierVelocityFeedback(gains, c, d);
  const double plain = BarrierStiffnessRatio(gains, c, 1.0, 1.0, 1e-3);
  EXPECT_NEAR(RegionBarrierStiffnessRatio(J, Mat3::Identity(), 2, 1.0, 1.0, 1e-3), plain, 1e-15);
  // the region scaled [3, 1]: |Abar^T grad d|^2 = 9, the ratio 0.115 becomes 1.03
  const Mat3 stretched = Vec3(3.0, 1.0, 1.0).asDiagonal();
  EXPECT_NEAR(RegionBarrierStiffnessRatio(J, stretched, 2, 1.0, 1.0, 1e-3), 9.0 * plain, 1e-12);
  EXPECT_NEAR(plain, 0.115, 5e-4);
  // scaled along the face instead: unchanged; rotated: the stretch seen along the normal
  EXPECT_NEAR(
      RegionBarrierStiffnessRatio(J, Mat3(Vec3(1.0, 3.0, 1.0).asDiagonal()), 2, 1.0, 1.0, 1e-3),
      plain, 1e-12);
  const Mat3 rot = AxisAngleRotation(Vec3::UnitZ(), 0.4);
  const Mat3 A_bar = rot * stretched;
  const double along = (A_bar.transpose() * d.gradient).squaredNorm();
  EXPECT_NEAR(RegionBarrierStiffnessRatio(J, A_bar, 2, 1.0, 1.0, 1e-3), along * plain, 1e-12);
  // beyond R and at r
  EXPECT_EQ(BarrierVelocityFeedback(gains, 0.6, d), Mat3::Zero());
  EXPECT_EQ(BarrierVelocityFeedback(gains, 0.25, d), Mat3::Zero());
}

TEST(ObstacleBarrier, StiffnessRatioIsMassEstimateTimesCurvatureTimesDtOverMass) {
  const ObstacleGains gains{0.5, 0.6, 0.25};
  for (const double c : {0.26, 0.3, 0.4, 0.55}) {
    const double curvature = ObstacleBarrier(gains, c).curvature;
    EXPECT_DOUBLE_EQ(BarrierStiffnessRatio(gains, c, 2.0, 1.5, 1e-3),
                     2.0 * std::abs(curvature) * 1e-3 / 1.5);
  }
  EXPECT_EQ(BarrierStiffnessRatio(gains, 0.6, 1.0, 1.0, 1e-3), 0.0);  // beyond R: no barrier
  EXPECT_EQ(BarrierStiffnessRatio(gains, 0.25, 1.0, 1.0, 1e-3),
            std::numeric_limits<double>::infinity());
  // it grows without bound towards r
  EXPECT_GT(BarrierStiffnessRatio(gains, 0.251, 1.0, 1.0, 1e-3),
            100.0 * BarrierStiffnessRatio(gains, 0.4, 1.0, 1.0, 1e-3));
  // docs/obstacles.md: k 0.5, R 0.3, r 0.05 at c = 0.118 m and dt = 1 ms gives about 60 (the
  // benchmark grid that blew up); the shipped scenes' gains at c = 0.4 m about 1.3
  EXPECT_NEAR(BarrierStiffnessRatio({0.5, 0.3, 0.05}, 0.118, 1.0, 1.0, 1e-3), 59.6, 0.1);
  EXPECT_NEAR(BarrierStiffnessRatio(gains, 0.4, 1.0, 1.0, 1e-3), 1.3, 0.2);
}

}  // namespace
}  // namespace rt
