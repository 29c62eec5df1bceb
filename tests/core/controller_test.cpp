// Tests for core/controller:
//  - xddot_r, T_dot and dzeta_dot against central time differences along moving trajectories of
//    six robots (collision and region terms active) in a moving, rotating, scaling, shearing
//    region, in 2D and 3D, for both potentials;
//  - sum_i drho_i = 0; xdot_i = xdot_r_i gives Tdot_i = -dzeta_i and s = 0;
//  - the regressor, the control law and the adaptive laws against their formulas;
//  - the safety flag and the minimum separation;
//  - closed loops on point masses written here (RK4, no Bullet) with unknown mass and damping and
//    a bounded disturbance: tracking, no safety violation, small s and dzeta at the end, for both
//    controller kinds; the Lyapunov function never increases with exact parameters;
//  - the discrete adaptive law: the explicit order diverges when k_theta |Y|^2 dt > k_s, the
//    library's semi-implicit order stays bounded;
//  - ValidateControllerModel and ParseControllerKind.
#include "core/controller.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/disturbance.h"
#include "core/region_metrics.h"
#include "tests/core/test_util.h"

namespace rt {
namespace {

using testing::RandomVec;
using testing::RelErr;

// ---- models ----

RegionMotion MovingMotion(int dim) {
  RegionMotion m;
  m.dim = dim;
  m.origin[0] = TimeFunction::Ramp(0.2, 0.3) + TimeFunction::Sinusoid(0.0, 0.4, 0.15, 0.0);
  m.origin[1] = TimeFunction::Sinusoid(-0.1, 0.6, 0.1, 0.5);
  m.rotation_angle = TimeFunction::Ramp(0.1, 0.2) + TimeFunction::Sinusoid(0.0, 0.3, 0.2, 0.0);
  m.scale[0] = TimeFunction::Sinusoid(1.1, 0.15, 0.12, 0.2);
  m.scale[1] = TimeFunction::Sinusoid(0.9, 0.1, 0.2, 1.0);
  m.shear[0] = TimeFunction::Sinusoid(0.1, 0.15, 0.17, 0.3);
  if (dim == 3) {
    m.origin[2] = TimeFunction::Sinusoid(0.3, 0.2, 0.13, 0.1);
    m.rotation_axis = Vec3(0.3, -0.5, 1.0).normalized();
    m.scale[2] = TimeFunction::Ramp(1.0, 0.05);
    m.shear[1] = TimeFunction::Sinusoid(0.0, 0.1, 0.1, 0.0);
    m.shear[2] = TimeFunction::Ramp(-0.05, 0.02);
  }
  return m;
}

RobotGains UniformGains() {
  RobotGains g;
  g.k_g = 1.5;
  g.alpha = 1.2;
  g.k_p = 0.8;
  g.R = 1.0;
  g.r = 0.3;
  g.k_s = 8.0;
  g.k_beta = 0.5;
  g.k_delta = 0.5;
  g.k_theta = 0.2;
  g.theta_hat0 = Vec2(1.0, 0.5);
  g.beta_hat0 = 0.1;
  g.delta0 = 1.0;
  return g;
}

ControllerModel MakeModel(int dim, ControllerKind kind, int n, const Vec3& semi_axes) {
  ControllerModel model;
  model.kind = kind;
  model.dim = dim;
  model.region.dim = dim;
  model.region.rows = {MakeEllipsoid(Vec3::Zero(), semi_axes)};
  model.motion = MovingMotion(dim);
  model.gains.assign(n, UniformGains());
  return model;
}

std::string KindName(ControllerKind kind) { return ControllerName(kind); }

// ---- derivative checks along a trajectory ----

struct Trajectory {
  std::vector<Vec3> x0, v0, a;  // x_i(t) = x0 + v0 (t - t0) + a (t - t0)^2 / 2
  double t0 = 0.0;
  std::vector<Vec3> X(double t) const {
    std::vector<Vec3> x(x0.size());
    const double s = t - t0;
    for (size_t i = 0; i < x.size(); ++i) x[i] = x0[i] + v0[i] * s + 0.5 * a[i] * s * s;
    return x;
  }
  std::vector<Vec3> V(double t) const {
    std::vector<Vec3> v(x0.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = v0[i] + a[i] * (t - t0);
    return v;
  }
};

/// Six robots placed in T space at t0: a pair and a triple inside each other's R (one triple
/// inside the region, a pair outside), one robot alone outside. Random perturbations, kept
/// only when every pair and row is clear of the switching surfaces (|T_i - T_j| = R, f_l = 0).
Trajectory MakeTrajectory(const ControllerModel& model, double t0, SplitMix64& rng) {
  const int dim = model.dim;
  const double R = model.gains[0].R, r = model.gains[0].r;
  const RegionFrame fr = EvaluateMotion(model.motion, t0);
  for (;;) {
    std::vector<Vec3> T = {Vec3(0.0, 0.0, 0.0), Vec3(0.6, 0.1, 0.2),  Vec3(0.2, 0.55, -0.2),
                           Vec3(2.6, 0.3, 0.1), Vec3(2.8, -0.4, 0.3), Vec3(-1.0, 3.0, 1.5)};
    for (Vec3& p : T) {
      p += RandomVec(rng, -0.1, 0.1, 3);
      ProjectToDim(dim, p);
    }
    bool clear = true;
    for (size_t i = 0; i < T.size(); ++i) {
      for (const RegionRow& row : model.region.rows)
        if (std::abs(RowValue(row, T[i], dim)) < 0.05) clear = false;
      for (size_t j = i + 1; j < T.size(); ++j) {
        const double d = (T[i] - T[j]).norm();
        if (std::abs(d - R) < 0.05 || d < r + 0.05) clear = false;
      }
    }
    if (!clear) continue;
    Trajectory traj;
    traj.t0 = t0;
    for (const Vec3& p : T) {
      traj.x0.push_back(fr.A_bar * p + fr.origin);
      traj.v0.push_back(RandomVec(rng, -0.4, 0.4, dim));
      traj.a.push_back(RandomVec(rng, -0.6, 0.6, dim));
    }
    return traj;
  }
}

TEST(Controller, ReferenceAccelerationIsTheTimeDerivativeOfReferenceVelocity) {
  SplitMix64 rng(606);
  const double h = 1e-5;
  for (const int dim : {2, 3}) {
    for (const ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
      const Vec3 axes = dim == 2 ? Vec3(1.5, 1.2, 1.0) : Vec3(1.5, 1.2, 1.1);
      ControllerModel model = MakeModel(dim, kind, 6, axes);
      model.region.rows.push_back(
          MakeHalfSpace(Vec3::Zero(), Vec3(-1.0, 0.3, dim == 3 ? 0.2 : 0.0), 1.5));
      ASSERT_NO_THROW(ValidateControllerModel(model));
      for (const double t0 : {0.35, 2.1, 4.7}) {
        SCOPED_TRACE("dim " + std::to_string(dim) + ", " + KindName(kind) + ", t0 " +
                     std::to_string(t0));
        const Trajectory traj = MakeTrajectory(model, t0, rng);
        ControllerData d = MakeControllerData(model), dp = d, dm = d;
        ComputeTrackingTerms(model, t0, traj.X(t0), traj.V(t0), d);
        ComputeTrackingTerms(model, t0 + h, traj.X(t0 + h), traj.V(t0 + h), dp);
        ComputeTrackingTerms(model, t0 - h, traj.X(t0 - h), traj.V(t0 - h), dm);
        ASSERT_FALSE(d.safety_violated);
        int collision_active = 0, region_active = 0;
        for (int i = 0; i < 6; ++i) {
          if (d.drho[i].norm() > 1e-3) ++collision_active;
          if (d.dxi[i].norm() > 1e-3) ++region_active;
          const Vec3 xddot_r_fd = (dp.xdot_r[i] - dm.xdot_r[i]) / (2.0 * h);
          const Vec3 T_dot_fd = (dp.T[i] - dm.T[i]) / (2.0 * h);
          const Vec3 dzeta_dot_fd = (dp.dzeta[i] - dm.dzeta[i]) / (2.0 * h);
          EXPECT_LT(RelErr(d.xddot_r[i], xddot_r_fd), 1e-6)
              << "robot " << i << ": " << d.xddot_r[i].transpose() << " vs FD "
              << xddot_r_fd.transpose();
          EXPECT_LT(RelErr(d.T_dot[i], T_dot_fd), 1e-6) << "robot " << i;
          EXPECT_LT(RelErr(d.dzeta_dot[i], dzeta_dot_fd), 1e-6) << "robot " << i;
          if (dim == 2) {
            EXPECT_EQ(d.xddot_r[i].z(), 0.0);
            EXPECT_EQ(d.xdot_r[i].z(), 0.0);
            EXPECT_EQ(d.dzeta[i].z(), 0.0);
          }
        }
        // xdot_r depends on positions and time only, not on the velocities
        ControllerData other = MakeControllerData(model);
        std::vector<Vec3> v_other = traj.V(t0);
        for (Vec3& v : v_other) {
          v = 3.0 * v + Vec3::Constant(0.7);
          ProjectToDim(dim, v);
        }
        ComputeTrackingTerms(model, t0, traj.X(t0), v_other, other);
        for (int i = 0; i < 6; ++i) {
          EXPECT_EQ(other.xdot_r[i], d.xdot_r[i]);
          EXPECT_NE(other.xddot_r[i], d.xddot_r[i]);
        }
        // the check covers both kinds of terms: the triple and the pair repel, the outside
        // robots are pulled
        EXPECT_GE(collision_active, 5);
        EXPECT_GE(region_active, 3);
        EXPECT_EQ(d.neighbors.Of(5).size(), 0u);
      }
    }
  }
}

TEST(Controller, CollisionForcesSumToZero) {
  SplitMix64 rng(4242);
  for (const int dim : {2, 3}) {
    ControllerModel model = MakeModel(dim, ControllerKind::kProposed, 40, Vec3(2.0, 2.0, 2.0));
    for (int trial = 0; trial < 20; ++trial) {
      // random positions in a box; resample any pair closer than r
      std::vector<Vec3> x(40);
      const RegionFrame fr = EvaluateMotion(model.motion, trial * 0.3);
      for (;;) {
        for (Vec3& p : x) p = fr.A_bar * RandomVec(rng, -2.5, 2.5, dim) + fr.origin;
        bool ok = true;
        for (int i = 0; i < 40 && ok; ++i)
          for (int j = i + 1; j < 40 && ok; ++j)
            ok = (fr.A * (x[i] - x[j])).norm() > model.gains[0].r + 1e-3;
        if (ok) break;
      }
      std::vector<Vec3> v(40);
      for (Vec3& p : v) p = RandomVec(rng, -1.0, 1.0, dim);
      ControllerData d = MakeControllerData(model);
      ComputeTrackingTerms(model, trial * 0.3, x, v, d);
      ASSERT_FALSE(d.safety_violated);
      Vec3 sum = Vec3::Zero(), sum_rate = Vec3::Zero();
      double scale = 0.0, scale_rate = 0.0;
      int active = 0;
      for (int i = 0; i < 40; ++i) {
        sum += d.drho[i];
        scale += d.drho[i].norm();
        if (d.drho[i].norm() > 0.0) ++active;
      }
      // their rates cancel too: with a region so large that dxi = 0 for everyone, dzeta_dot is
      // the collision part sum_j Hess U_ij (Tdot_i - Tdot_j) alone
      ControllerModel no_region = model;
      no_region.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3::Constant(1e6))};
      ControllerData e = MakeControllerData(no_region);
      ComputeTrackingTerms(no_region, trial * 0.3, x, v, e);
      for (int i = 0; i < 40; ++i) {
        EXPECT_EQ(e.dxi[i], Vec3::Zero());
        sum_rate += e.dzeta_dot[i];
        scale_rate += e.dzeta_dot[i].norm();
      }
      EXPECT_GT(active, 5) << "trial " << trial;
      EXPECT_LT(sum.norm(), 1e-13 * scale) << "dim " << dim << " trial " << trial;
      EXPECT_LT(sum_rate.norm(), 1e-13 * scale_rate) << "dim " << dim << " trial " << trial;
    }
  }
}

// Every stage split into chunks (as the simulator's threads do) gives bit-identical results.
TEST(Controller, ChunkedStagesAreBitIdenticalToSerial) {
  SplitMix64 rng(99);
  for (const int dim : {2, 3}) {
    const ControllerModel model = MakeModel(dim, ControllerKind::kProposed, 6, Vec3(1.5, 1.2, 1.1));
    const Trajectory traj = MakeTrajectory(model, 0.4, rng);
    const std::vector<Vec3> x = traj.X(0.4), v = traj.V(0.4);
    ControllerData serial = MakeControllerData(model), chunked = MakeControllerData(model);
    ComputeTrackingTerms(model, 0.4, x, v, serial);
    IntegrateAdaptiveLaws(model, 1e-3, serial);
    ComputeControlInput(model, serial);
    const ParallelFor split = test::ChunkedFor(5);
    ComputeTrackingTerms(model, 0.4, x, v, chunked, split);
    IntegrateAdaptiveLaws(model, 1e-3, chunked, split);
    ComputeControlInput(model, chunked, split);
    EXPECT_EQ(serial.min_sep_T, chunked.min_sep_T);
    EXPECT_EQ(serial.min_sep_pair[0], chunked.min_sep_pair[0]);
    EXPECT_EQ(serial.min_sep_pair[1], chunked.min_sep_pair[1]);
    EXPECT_EQ(serial.safety_violated, chunked.safety_violated);
    for (int i = 0; i < 6; ++i) {
      EXPECT_EQ(serial.tau[i], chunked.tau[i]) << i;
      EXPECT_EQ(serial.xddot_r[i], chunked.xddot_r[i]) << i;
      EXPECT_EQ(serial.theta_hat[i], chunked.theta_hat[i]) << i;
      EXPECT_EQ(serial.beta_hat[i], chunked.beta_hat[i]) << i;
    }
  }
}

TEST(Controller, SharedFiguresAreTheOnesTheyReplace) {
  // what stage 1 computes once for the later stages and the metrics: the world distance to the
  // region (RegionWorldDistance) and |s|; and delta's decay with robots of different k_delta
  SplitMix64 rng(5);
  for (const int dim : {2, 3}) {
    ControllerModel model = MakeModel(dim, ControllerKind::kProposed, 6, Vec3(1.5, 1.2, 1.1));
    for (int i = 0; i < 6; ++i) model.gains[i].k_delta = i % 3 == 0 ? 0.3 : 0.1;
    const Trajectory traj = MakeTrajectory(model, 0.7, rng);
    const std::vector<Vec3> x = traj.X(0.7), v = traj.V(0.7);
    ControllerData d = MakeControllerData(model);
    ComputeTrackingTerms(model, 0.7, x, v, d);
    int outside = 0;
    for (int i = 0; i < 6; ++i) {
      const double distance = RegionWorldDistance(model.region, d.frame, x[i]);
      EXPECT_EQ(d.region_distance[i], distance) << i;
      EXPECT_EQ(d.region_distance[i] > 0.0, d.max_row[i] > 0.0) << i;
      outside += distance > 0.0;
      EXPECT_EQ(d.s_norm[i], d.s[i].norm()) << i;
    }
    EXPECT_GT(outside, 0);
    EXPECT_LT(outside, 6);
    const double dt = 1e-3;
    const ControllerData before = d;
    IntegrateAdaptiveLaws(model, dt, d);
    for (int i = 0; i < 6; ++i)
      EXPECT_EQ(d.delta[i], before.delta[i] * std::exp(-model.gains[i].k_delta * dt)) << i;
  }
}

TEST(Controller, ReferenceVelocityIsGradientDescentInT) {
  SplitMix64 rng(17);
  for (const int dim : {2, 3}) {
    for (const ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
      const ControllerModel model = MakeModel(dim, kind, 6, Vec3(1.5, 1.2, 1.1));
      for (const double t : {0.5, 3.3}) {
        const Trajectory traj = MakeTrajectory(model, t, rng);
        ControllerData d = MakeControllerData(model);
        ComputeTrackingTerms(model, t, traj.X(t), traj.V(t), d);
        const std::vector<Vec3> v_ref = d.xdot_r;
        ComputeTrackingTerms(model, t, traj.X(t), v_ref, d);
        for (int i = 0; i < 6; ++i) {
          EXPECT_LT((d.T_dot[i] + d.dzeta[i]).norm(), 1e-12 * std::max(1.0, d.dzeta[i].norm()))
              << "robot " << i;
          EXPECT_LT(d.s[i].norm(), 1e-15 * std::max(1.0, v_ref[i].norm()));
        }
      }
    }
  }
}

TEST(Controller, RegressorControlLawAndAdaptiveLaws) {
  SplitMix64 rng(3);
  ControllerModel model = MakeModel(3, ControllerKind::kProposed, 6, Vec3(1.5, 1.2, 1.1));
  model.gravity = 9.81;
  for (int i = 0; i < 6; ++i) {  // distinct gains per robot
    model.gains[i].k_s = 5.0 + i;
    model.gains[i].k_theta = 0.1 * (i + 1);
    model.gains[i].k_beta = 0.3 + 0.1 * i;
    model.gains[i].k_delta = 0.2 + 0.05 * i;
    model.gains[i].beta_hat0 = 0.2 * i;
    model.gains[i].delta0 = 0.5 + i;
    model.gains[i].theta_hat0 = Vec2(1.0 + 0.1 * i, 0.2 * i);
  }
  ASSERT_NO_THROW(ValidateControllerModel(model));
  const Trajectory traj = MakeTrajectory(model, 1.0, rng);
  ControllerData d = MakeControllerData(model);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(d.theta_hat[i], model.gains[i].theta_hat0);
    EXPECT_EQ(d.beta_hat[i], model.gains[i].beta_hat0);
    EXPECT_EQ(d.delta[i], model.gains[i].delta0);
  }
  ComputeTrackingTerms(model, 1.0, traj.X(1.0), traj.V(1.0), d);
  const ControllerData before = d;
  const double dt = 0.01;
  IntegrateAdaptiveLaws(model, dt, d);
  ComputeControlInput(model, d);
  for (int i = 0; i < 6; ++i) {
    const RobotGains& g = model.gains[i];
    // regressor [xddot_r + g e_z, xdot_r]
    const Eigen::Matrix<double, 3, 2> Y = Regressor(model, d, i);
    EXPECT_EQ(Vec3(Y.col(0)), Vec3(d.xddot_r[i] + Vec3(0.0, 0.0, 9.81)));
    EXPECT_EQ(Vec3(Y.col(1)), d.xdot_r[i]);
    // adaptive laws, one semi-implicit step
    const Vec2 theta = before.theta_hat[i] - dt * g.k_theta * Y.transpose() * before.s[i];
    EXPECT_LT((d.theta_hat[i] - theta).norm(), 1e-14 * std::max(1.0, theta.norm()));
    EXPECT_NEAR(d.beta_hat[i], before.beta_hat[i] + dt * g.k_beta * before.s[i].norm(), 1e-15);
    EXPECT_NEAR(d.delta[i], before.delta[i] * std::exp(-g.k_delta * dt), 1e-15);
    // control law with the updated estimates
    const Vec3& s = d.s[i];
    const double b = d.beta_hat[i];
    const Vec3 v_robust = -b * b * s / (b * s.norm() + d.delta[i]);
    const Vec3 tau =
        -g.k_s * s - d.frame.A.transpose() * d.dzeta[i] + Y * d.theta_hat[i] + v_robust;
    EXPECT_LT((d.v_robust[i] - v_robust).norm(), 1e-14 * std::max(1.0, v_robust.norm()));
    EXPECT_LT((d.tau[i] - tau).norm(), 1e-12 * std::max(1.0, tau.norm())) << "robot " << i;
    // |v_robust| < beta_hat: the robust term never exceeds the estimated bound
    EXPECT_LT(d.v_robust[i].norm(), std::max(b, 1e-300));
  }
  // robot 0 has beta_hat = 0 at the start: no robust term then
  ControllerData fresh = MakeControllerData(model);
  ComputeTrackingTerms(model, 1.0, traj.X(1.0), traj.V(1.0), fresh);
  ComputeControlInput(model, fresh);
  EXPECT_EQ(fresh.v_robust[0], Vec3::Zero());
}

TEST(Controller, SafetyFlagAndMinimumSeparation) {
  ControllerModel model = MakeModel(2, ControllerKind::kProposed, 3, Vec3(2.0, 2.0, 1.0));
  model.motion = RegionMotion();                 // identity: T = x
  for (RobotGains& g : model.gains) g.r = 0.25;  // exact in binary
  const std::vector<Vec3> v(3, Vec3::Zero());
  ControllerData d = MakeControllerData(model);
  // far apart: no neighbours, separation +inf
  ComputeTrackingTerms(model, 0.0, std::vector<Vec3>{Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(0, 3, 0)},
                       v, d);
  EXPECT_FALSE(d.safety_violated);
  EXPECT_EQ(d.min_sep_T, std::numeric_limits<double>::infinity());
  EXPECT_EQ(d.min_sep_pair[0], -1);
  // 1 and 2 at distance 0.5 (between r = 0.3 and R = 1)
  ComputeTrackingTerms(model, 0.0, std::vector<Vec3>{Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(3, 0.5, 0)},
                       v, d);
  EXPECT_FALSE(d.safety_violated);
  EXPECT_NEAR(d.min_sep_T, 0.5, 1e-15);
  EXPECT_EQ(d.min_sep_pair[0], 1);
  EXPECT_EQ(d.min_sep_pair[1], 2);
  // the gradient points to the other robot, so Tdot = -drho pushes them apart in y
  EXPECT_GT(d.drho[1].y(), 0.0);
  EXPECT_LT(d.drho[2].y(), 0.0);
  EXPECT_GT(d.collision_potential[1], 0.0);
  // 0 and 2 at distance 0.2 < r = 0.25: a violation, the term is skipped (no infinity, no NaN)
  ComputeTrackingTerms(model, 0.0,
                       std::vector<Vec3>{Vec3(3, 0.7, 0), Vec3(3, 0, 0), Vec3(3, 0.5, 0)}, v, d);
  EXPECT_TRUE(d.safety_violated);
  EXPECT_NEAR(d.min_sep_T, 0.2, 1e-15);
  EXPECT_EQ(d.min_sep_pair[0], 0);
  EXPECT_EQ(d.min_sep_pair[1], 2);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(d.drho[i].allFinite());
    EXPECT_TRUE(std::isfinite(d.collision_potential[i]));
  }
  // exactly at r counts as a violation too
  ComputeTrackingTerms(model, 0.0,
                       std::vector<Vec3>{Vec3(3, 0.75, 0), Vec3(9, 0, 0), Vec3(3, 0.5, 0)}, v, d);
  EXPECT_EQ(d.min_sep_T, 0.25);
  EXPECT_TRUE(d.safety_violated);
  // and just outside r is not
  ComputeTrackingTerms(model, 0.0,
                       std::vector<Vec3>{Vec3(3, 0.7501, 0), Vec3(9, 0, 0), Vec3(3, 0.5, 0)}, v, d);
  EXPECT_FALSE(d.safety_violated);
}

// ---- closed loops on point masses ----

/// M xddot + eta xdot + M g e_z + tau_d(t) = tau, tau held over the step, RK4.
struct PointMasses {
  int dim = 2;
  double gravity = 0.0;
  std::vector<double> mass, damping;
  std::vector<RobotDisturbance> disturbance;
  std::vector<Vec3> x, v;

  Vec3 Accel(int i, double t, const Vec3& vel, const Vec3& tau) const {
    Vec3 force = tau - damping[i] * vel - disturbance[i].Eval(t);
    force.z() -= mass[i] * gravity;
    Vec3 a = force / mass[i];
    ProjectToDim(dim, a);
    return a;
  }
  void Step(double t, double dt, const std::vector<Vec3>& tau) {
    for (size_t i = 0; i < x.size(); ++i) {
      const int k = static_cast<int>(i);
      const Vec3 x0 = x[i], v0 = v[i];
      const Vec3 k1x = v0, k1v = Accel(k, t, v0, tau[i]);
      const Vec3 k2x = v0 + 0.5 * dt * k1v, k2v = Accel(k, t + 0.5 * dt, k2x, tau[i]);
      const Vec3 k3x = v0 + 0.5 * dt * k2v, k3v = Accel(k, t + 0.5 * dt, k3x, tau[i]);
      const Vec3 k4x = v0 + dt * k3v, k4v = Accel(k, t + dt, k4x, tau[i]);
      x[i] = x0 + dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
      v[i] = v0 + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
  }
};

struct LoopResult {
  bool ever_violated = false;
  bool finite = true;
  double final_max_row = 0.0, final_s = 0.0, final_dzeta = 0.0, max_s = 0.0;
  double min_sep_T = std::numeric_limits<double>::infinity();
  double worst_lyapunov_increase = -std::numeric_limits<double>::infinity();  // relative
  double lyapunov_first = 0.0, lyapunov_last = 0.0;
  double max_tau = 0.0, max_tau_applied = 0.0, max_beta_hat = 0.0, max_theta_hat = 0.0;
  long saturated_steps = 0;  ///< robot-steps with |tau| > max_force
  ControllerData data;
};

enum class Order { kSemiImplicit, kExplicit };

/// Runs the three stages and the plant for `steps` steps of dt.
LoopResult RunLoop(const ControllerModel& model, PointMasses plant, double dt, int steps,
                   Order order = Order::kSemiImplicit, const std::vector<double>* beta = nullptr) {
  LoopResult out;
  out.data = MakeControllerData(model);
  ControllerData& d = out.data;
  double t = 0.0, V_previous = 0.0;
  for (int k = 0; k <= steps; ++k) {
    ComputeTrackingTerms(model, t, plant.x, plant.v, d);
    out.ever_violated = out.ever_violated || d.safety_violated;
    out.min_sep_T = std::min(out.min_sep_T, d.min_sep_T);
    for (const Vec3& s : d.s) {
      out.max_s = std::max(out.max_s, s.norm());
      if (!s.allFinite()) out.finite = false;
    }
    if (!out.finite || k == steps) break;
    if (beta != nullptr) {
      const double V = LyapunovFunction(model, d, plant.mass, plant.damping, *beta);
      if (k == 0) out.lyapunov_first = V;
      if (k > 0)
        out.worst_lyapunov_increase =
            std::max(out.worst_lyapunov_increase, (V - V_previous) / std::abs(V_previous));
      V_previous = V;
      out.lyapunov_last = V;
    }
    if (order == Order::kSemiImplicit) {
      IntegrateAdaptiveLaws(model, dt, d);
      ComputeControlInput(model, d);
    } else {  // explicit: tau from the old theta_hat, then the update
      ComputeControlInput(model, d);
      IntegrateAdaptiveLaws(model, dt, d);
    }
    plant.Step(t, dt, d.tau_applied);  // sat(tau); tau itself when unlimited
    for (int i = 0; i < static_cast<int>(d.tau.size()); ++i) {
      out.max_tau = std::max(out.max_tau, d.tau[i].norm());
      out.max_tau_applied = std::max(out.max_tau_applied, d.tau_applied[i].norm());
      out.saturated_steps += d.saturated[i];
      out.max_beta_hat = std::max(out.max_beta_hat, d.beta_hat[i]);
      out.max_theta_hat = std::max(out.max_theta_hat, d.theta_hat[i].norm());
    }
    t += dt;
  }
  for (size_t i = 0; i < d.s.size(); ++i) {
    out.final_s = std::max(out.final_s, d.s[i].norm());
    out.final_dzeta = std::max(out.final_dzeta, d.dzeta[i].norm());
    out.final_max_row = i == 0 ? d.max_row[i] : std::max(out.final_max_row, d.max_row[i]);
  }
  return out;
}

/// 4 robots outside a moving, rotating ellipse, two of them starting within R of each other.
void MakeTrackingLoop(int dim, ControllerKind kind, double disturbance_bound,
                      ControllerModel& model, PointMasses& plant) {
  model = ControllerModel();
  model.kind = kind;
  model.dim = dim;
  model.region.dim = dim;
  model.region.rows = {
      MakeEllipsoid(Vec3::Zero(), dim == 2 ? Vec3(3.0, 2.0, 1.0) : Vec3(3.0, 2.0, 1.5))};
  model.motion.dim = dim;
  model.motion.origin[0] = TimeFunction::Ramp(0.0, 0.3);
  model.motion.origin[1] = TimeFunction::Sinusoid(0.0, 1.0, 0.05, 0.0);
  model.motion.rotation_angle = TimeFunction::Ramp(0.0, 0.1);
  model.motion.scale[0] = TimeFunction::Sinusoid(1.0, 0.1, 0.05, 0.0);
  if (dim == 3) {
    model.motion.rotation_axis = Vec3(0.0, 0.3, 1.0).normalized();
    model.gravity = 9.81;
  }
  RobotGains g;
  g.k_g = 4.0;
  g.alpha = 1.0;
  g.k_p = 0.5;
  g.R = 1.0;
  g.r = 0.4;
  g.k_s = 10.0;
  g.k_beta = 2.0;
  g.k_delta = 0.5;
  g.k_theta = 0.5;
  g.theta_hat0 = Vec2(1.0, 1.0);
  g.beta_hat0 = 0.0;
  g.delta0 = 1.0;
  model.gains.assign(4, g);
  ValidateControllerModel(model);

  plant = PointMasses();
  plant.dim = dim;
  plant.gravity = model.gravity;
  plant.mass = {1.5, 0.8, 2.0, 1.2};
  plant.damping = {0.3, 0.9, 0.1, 0.5};
  plant.x = {Vec3(-5.0, 4.0, 0.0), Vec3(-5.8, 4.3, 0.0), Vec3(6.0, -3.0, 0.0),
             Vec3(1.0, -6.0, 0.0)};
  if (dim == 3) {
    plant.x[0].z() = 2.0;
    plant.x[1].z() = 2.2;
    plant.x[2].z() = -1.0;
    plant.x[3].z() = 3.0;
  }
  plant.v = {Vec3(0.5, 0.0, 0.0), Vec3::Zero(), Vec3(0.0, 0.3, 0.0), Vec3(-0.2, 0.0, 0.0)};
  DisturbanceSpec spec;
  spec.kind = disturbance_bound > 0.0 ? DisturbanceKind::kRandom : DisturbanceKind::kNone;
  spec.bound = disturbance_bound;
  spec.components = 5;
  spec.frequency_min_hz = 0.1;
  spec.frequency_max_hz = 1.0;
  plant.disturbance = MakeDisturbances(spec, 4, dim, 99);
}

TEST(ControllerLoop, TracksMovingRegionWithUnknownParametersAndDisturbance) {
  for (const int dim : {2, 3}) {
    SCOPED_TRACE("dim " + std::to_string(dim));
    ControllerModel model;
    PointMasses plant;
    MakeTrackingLoop(dim, ControllerKind::kProposed, 0.5, model, plant);
    // the robots start outside, two of them within R of each other
    {
      ControllerData d0 = MakeControllerData(model);
      ComputeTrackingTerms(model, 0.0, plant.x, plant.v, d0);
      for (int i = 0; i < 4; ++i) EXPECT_GT(d0.max_row[i], 0.5) << "robot " << i;
      EXPECT_GT(d0.drho[0].norm(), 0.0);
    }
    const LoopResult res = RunLoop(model, plant, 1e-3, 25000);
    ASSERT_TRUE(res.finite);
    EXPECT_FALSE(res.ever_violated);
    EXPECT_GT(res.min_sep_T, model.gains[0].r);
    EXPECT_LE(res.final_max_row, 5e-3);
    EXPECT_LT(res.final_s, 2e-2);
    EXPECT_LT(res.final_dzeta, 2e-2);
    // the disturbance estimate grew towards (at least a part of) the true bound
    for (int i = 0; i < 4; ++i) EXPECT_GT(res.data.beta_hat[i], 0.05) << "robot " << i;
  }
}

TEST(ControllerLoop, BothControllerKindsTrack) {
  for (const ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
    SCOPED_TRACE(KindName(kind));
    ControllerModel model;
    PointMasses plant;
    MakeTrackingLoop(2, kind, 0.2, model, plant);
    const LoopResult res = RunLoop(model, plant, 1e-3, 20000);
    ASSERT_TRUE(res.finite);
    EXPECT_FALSE(res.ever_violated);
    EXPECT_LE(res.final_max_row, 1e-2);
    EXPECT_LT(res.final_s, 5e-2);
    EXPECT_LT(res.final_dzeta, 5e-2);
  }
}

TEST(ControllerLoop, LyapunovFunctionNeverIncreasesWithExactParameters) {
  for (const int dim : {2, 3}) {
    for (const ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
      SCOPED_TRACE("dim " + std::to_string(dim) + ", " + KindName(kind));
      ControllerModel model;
      PointMasses plant;
      MakeTrackingLoop(dim, kind, 0.0, model, plant);
      for (int i = 0; i < 4; ++i) {
        model.gains[i].theta_hat0 = Vec2(plant.mass[i], plant.damping[i]);
        model.gains[i].beta_hat0 = 0.0;
        // a small k_s: V then decreases only because -A^T dzeta cancels the cross term
        // dzeta^T A s (with a large k_s, -|dzeta|^2 - k_s |s|^2 would dominate it anyway)
        model.gains[i].k_s = 0.3;
      }
      const std::vector<double> beta(4, 0.0);
      const LoopResult res = RunLoop(model, plant, 1e-4, 20000, Order::kSemiImplicit, &beta);
      ASSERT_TRUE(res.finite);
      EXPECT_FALSE(res.ever_violated);
      // per step, V may only rise by integration error: far below its own size
      EXPECT_LT(res.worst_lyapunov_increase, 1e-9);
      // and it really decreases
      EXPECT_LT(res.lyapunov_last, 0.5 * res.lyapunov_first);
    }
  }
}

TEST(ControllerLoop, SemiImplicitAdaptiveLawStaysBoundedWhereExplicitDiverges) {
  // one robot at distance D = 20 from a static unit circle with the quadratic potential:
  // |xdot_r| = k_g (D - 1) = 19 and |xddot_r| up to about as much, so with k_theta = 20 and
  // dt = 0.01, k_theta |Y|^2 dt = 72..144 > k_s = 10 (explicit order unstable), while
  // k_theta |Y|^2 dt^2 / M = 0.72..1.44 < 4 - 2 k_s dt / M = 3.8 (semi-implicit order stable)
  ControllerModel model;
  model.kind = ControllerKind::kConventional;
  model.dim = 2;
  model.region.dim = 2;
  model.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(1.0, 1.0, 1.0))};
  model.motion.dim = 2;
  RobotGains g;
  g.k_g = 1.0;
  g.k_s = 10.0;
  g.k_theta = 20.0;
  g.theta_hat0 = Vec2(2.0, 0.0);
  g.beta_hat0 = 0.0;
  model.gains = {g};
  ASSERT_NO_THROW(ValidateControllerModel(model));
  PointMasses plant;
  plant.mass = {1.0};
  plant.damping = {0.5};
  plant.disturbance = {RobotDisturbance()};
  plant.x = {Vec3(20.0, 0.0, 0.0)};
  plant.v = {Vec3::Zero()};
  const double dt = 0.01;
  {
    ControllerData d = MakeControllerData(model);
    ComputeTrackingTerms(model, 0.0, plant.x, plant.v, d);
    const double Y2 = Regressor(model, d, 0).squaredNorm();
    EXPECT_GT(g.k_theta * Y2 * dt, g.k_s);  // the regime of the paragraph in controller.h
  }
  const LoopResult semi = RunLoop(model, plant, dt, 1500, Order::kSemiImplicit);
  const LoopResult expl = RunLoop(model, plant, dt, 1500, Order::kExplicit);
  // semi-implicit: bounded, converges to the region
  ASSERT_TRUE(semi.finite);
  EXPECT_LT(semi.max_s, 100.0);
  EXPECT_LE(semi.final_max_row, 1e-3);
  EXPECT_LT(semi.final_s, 1e-3);
  // theta_hat drifts along the direction this trajectory does not excite (xddot_r = -xdot_r
  // here, so Y has rank one), but stays bounded
  EXPECT_TRUE(semi.data.theta_hat[0].allFinite());
  EXPECT_LT(semi.data.theta_hat[0].norm(), 1e3);
  // explicit: grows by orders of magnitude (or overflows)
  EXPECT_TRUE(!expl.finite || expl.max_s > 1e4 * semi.max_s)
      << "explicit max |s| " << expl.max_s << ", semi-implicit " << semi.max_s;
}

// ---- validation and names ----

void ExpectInvalid(const ControllerModel& model, const std::string& needle1,
                   const std::string& needle2 = "") {
  try {
    ValidateControllerModel(model);
    FAIL() << "expected invalid_argument containing '" << needle1 << "'";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle1), std::string::npos) << what;
    if (!needle2.empty()) {
      EXPECT_NE(what.find(needle2), std::string::npos) << what;
    }
  }
}

TEST(Controller, ValidateControllerModel) {
  const ControllerModel ok = MakeModel(2, ControllerKind::kProposed, 3, Vec3(2.0, 1.0, 1.0));
  EXPECT_NO_THROW(ValidateControllerModel(ok));

  ControllerModel m = ok;
  m.gains[1].r = m.gains[1].R;
  ExpectInvalid(m, "r must be smaller than R", "robot 1");
  m.gains[1].r = 2.0 * m.gains[1].R;
  ExpectInvalid(m, "r must be smaller than R", "robot 1");

  // every gain must be positive and finite, and the message names it and the robot
  struct Field {
    const char* name;
    double RobotGains::*member;
  };
  const Field fields[] = {{"k_g", &RobotGains::k_g},
                          {"alpha", &RobotGains::alpha},
                          {"k_p", &RobotGains::k_p},
                          {"k_s", &RobotGains::k_s},
                          {"k_beta", &RobotGains::k_beta},
                          {"k_delta", &RobotGains::k_delta},
                          {"k_theta", &RobotGains::k_theta},
                          {"delta0", &RobotGains::delta0},
                          {"r", &RobotGains::r},
                          {"R", &RobotGains::R}};
  for (const Field& f : fields) {
    for (const double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
      m = ok;
      m.gains[2].*f.member = bad;
      SCOPED_TRACE(std::string(f.name) + " = " + std::to_string(bad));
      ExpectInvalid(m, std::string(f.name) + " must be positive", "robot 2");
    }
  }
  m = ok;
  m.gains[0].beta_hat0 = -0.1;
  ExpectInvalid(m, "beta_hat0", "robot 0");
  m = ok;
  m.gains[0].beta_hat0 = 0.0;  // zero is allowed
  EXPECT_NO_THROW(ValidateControllerModel(m));
  m.gains[0].theta_hat0 = Vec2(std::nan(""), 1.0);
  ExpectInvalid(m, "theta_hat0", "robot 0");
  m = ok;
  m.gains[0].theta_hat0 = Vec2(-1.0, 0.0);  // any finite initial estimate is allowed
  EXPECT_NO_THROW(ValidateControllerModel(m));

  m = ok;
  m.dim = 4;
  ExpectInvalid(m, "dim");
  m = ok;
  m.region.dim = 3;
  ExpectInvalid(m, "region dim");
  m = ok;
  m.motion.dim = 3;
  ExpectInvalid(m, "motion dim");
  m = ok;
  m.gravity = 9.81;
  ExpectInvalid(m, "gravity");
  m = MakeModel(3, ControllerKind::kProposed, 2, Vec3(2.0, 1.0, 1.0));
  m.gravity = 9.81;
  EXPECT_NO_THROW(ValidateControllerModel(m));
  m.gravity = -9.81;
  ExpectInvalid(m, "gravity");
  m = ok;
  m.region.rows[0].semi_axes.x() = -1.0;
  ExpectInvalid(m, "semi-axes");
  m = MakeModel(3, ControllerKind::kProposed, 2, Vec3(2.0, 1.0, 1.0));
  m.motion.rotation_axis = Vec3(1.0, 1.0, 0.0);
  ExpectInvalid(m, "rotation_axis");
}

TEST(Controller, ParseControllerKind) {
  EXPECT_EQ(ParseControllerKind("proposed"), ControllerKind::kProposed);
  EXPECT_EQ(ParseControllerKind("conventional"), ControllerKind::kConventional);
  for (const ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional})
    EXPECT_EQ(ParseControllerKind(ControllerName(kind)), kind);
  for (const std::string bad : {"", "Proposed", "quadratic", "proposed "}) {
    try {
      ParseControllerKind(bad);
      FAIL() << "expected invalid_argument for '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + bad + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(Controller, SingularTransformPropagates) {
  ControllerModel model = MakeModel(2, ControllerKind::kProposed, 2, Vec3(2.0, 1.0, 1.0));
  model.motion.scale[0] = TimeFunction::Ramp(1.0, -1.0);
  ControllerData d = MakeControllerData(model);
  const std::vector<Vec3> x = {Vec3(0.0, 0.0, 0.0), Vec3(3.0, 0.0, 0.0)}, v(2, Vec3::Zero());
  EXPECT_NO_THROW(ComputeTrackingTerms(model, 0.5, x, v, d));
  EXPECT_THROW(ComputeTrackingTerms(model, 1.0, x, v, d), SingularTransformError);
}

// ---- smooth potentials in the controller ----

struct Variant {
  std::string name;
  CollisionPotentialKind collision;
  RegionSmoothing smoothing;
};

std::vector<Variant> SmoothVariants() {
  return {{"smooth collision", CollisionPotentialKind::kSmooth, RegionSmoothing::kPaper},
          {"cubic blend", CollisionPotentialKind::kPaper, RegionSmoothing::kCubicBlend},
          {"both smooth", CollisionPotentialKind::kSmooth, RegionSmoothing::kCubicBlend}};
}

TEST(ControllerSmooth, ReferenceAccelerationIsTheTimeDerivativeOfReferenceVelocity) {
  SplitMix64 rng(707);
  const double h = 1e-5;
  for (const int dim : {2, 3}) {
    for (const ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
      for (const Variant& variant : SmoothVariants()) {
        ControllerModel model =
            MakeModel(dim, kind, 6, dim == 2 ? Vec3(1.5, 1.2, 1.0) : Vec3(1.5, 1.2, 1.1));
        model.collision_potential = variant.collision;
        model.region_smoothing = variant.smoothing;
        model.region_smoothing_width = 0.3;  // some robots in the blend band
        ASSERT_NO_THROW(ValidateControllerModel(model));
        for (const double t0 : {0.35, 2.1}) {
          SCOPED_TRACE("dim " + std::to_string(dim) + ", " + KindName(kind) + ", " + variant.name +
                       ", t0 " + std::to_string(t0));
          const Trajectory traj = MakeTrajectory(model, t0, rng);
          ControllerData d = MakeControllerData(model), dp = d, dm = d;
          ComputeTrackingTerms(model, t0, traj.X(t0), traj.V(t0), d);
          ComputeTrackingTerms(model, t0 + h, traj.X(t0 + h), traj.V(t0 + h), dp);
          ComputeTrackingTerms(model, t0 - h, traj.X(t0 - h), traj.V(t0 - h), dm);
          int collision_active = 0, region_active = 0;
          for (int i = 0; i < 6; ++i) {
            if (d.drho[i].norm() > 1e-4) ++collision_active;
            if (d.dxi[i].norm() > 1e-4) ++region_active;
            EXPECT_LT(RelErr(d.xddot_r[i], Vec3((dp.xdot_r[i] - dm.xdot_r[i]) / (2.0 * h))), 1e-6)
                << "robot " << i;
            EXPECT_LT(RelErr(d.dzeta_dot[i], Vec3((dp.dzeta[i] - dm.dzeta[i]) / (2.0 * h))), 1e-6)
                << "robot " << i;
          }
          EXPECT_GE(collision_active, 5);
          EXPECT_GE(region_active, 3);
        }
      }
    }
  }
}

TEST(ControllerSmooth, CollisionForcesAndRatesSumToZero) {
  SplitMix64 rng(5151);
  for (const int dim : {2, 3}) {
    ControllerModel model =
        MakeModel(dim, ControllerKind::kProposed, 40, Vec3::Constant(1e6));  // no region force
    model.collision_potential = CollisionPotentialKind::kSmooth;
    for (int trial = 0; trial < 10; ++trial) {
      const RegionFrame fr = EvaluateMotion(model.motion, trial * 0.3);
      std::vector<Vec3> x(40), v(40);
      for (;;) {
        for (Vec3& p : x) p = fr.A_bar * RandomVec(rng, -2.5, 2.5, dim) + fr.origin;
        bool ok = true;
        for (int i = 0; i < 40 && ok; ++i)
          for (int j = i + 1; j < 40 && ok; ++j)
            ok = (fr.A * (x[i] - x[j])).norm() > model.gains[0].r + 1e-3;
        if (ok) break;
      }
      for (Vec3& p : v) p = RandomVec(rng, -1.0, 1.0, dim);
      ControllerData d = MakeControllerData(model);
      ComputeTrackingTerms(model, trial * 0.3, x, v, d);
      Vec3 sum = Vec3::Zero(), sum_rate = Vec3::Zero();
      double scale = 0.0, scale_rate = 0.0;
      int active = 0;
      for (int i = 0; i < 40; ++i) {
        sum += d.drho[i];
        sum_rate += d.dzeta_dot[i];
        scale += d.drho[i].norm();
        scale_rate += d.dzeta_dot[i].norm();
        if (d.drho[i].norm() > 0.0) ++active;
      }
      EXPECT_GT(active, 5);
      EXPECT_LT(sum.norm(), 1e-13 * scale) << "dim " << dim << " trial " << trial;
      EXPECT_LT(sum_rate.norm(), 1e-13 * scale_rate) << "dim " << dim << " trial " << trial;
    }
  }
}

TEST(ControllerSmooth, CollisionRateIsContinuousWhenANeighbourEntersR) {
  // two robots approaching, at T-distance just inside and just outside R: the paper's dzeta_dot
  // jumps by 2 phi'(R^2) (u . du) u, the smooth one does not
  for (const CollisionPotentialKind kind :
       {CollisionPotentialKind::kPaper, CollisionPotentialKind::kSmooth}) {
    ControllerModel model = MakeModel(2, ControllerKind::kProposed, 2, Vec3::Constant(1e6));
    model.motion = RegionMotion();  // T = x
    model.collision_potential = kind;
    const double R = model.gains[0].R;
    const std::vector<Vec3> v = {Vec3(0.5, 0.0, 0.0), Vec3(-0.5, 0.0, 0.0)};
    double rate[2];
    int k = 0;
    for (const double d : {R * (1.0 - 1e-9), R * (1.0 + 1e-9)}) {
      ControllerData data = MakeControllerData(model);
      ComputeTrackingTerms(model, 0.0, std::vector<Vec3>{Vec3::Zero(), Vec3(d, 0.0, 0.0)}, v, data);
      rate[k++] = data.dzeta_dot[0].norm();
    }
    EXPECT_EQ(rate[1], 0.0);
    if (kind == CollisionPotentialKind::kPaper) {
      EXPECT_GT(rate[0], 0.1) << "the paper's potential is only C1 at R";
    } else {
      EXPECT_LT(rate[0], 1e-7);
    }
  }
}

TEST(ControllerSmooth, LyapunovFunctionNeverIncreasesWithExactParameters) {
  for (const int dim : {2, 3}) {
    for (const ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
      for (const Variant& variant : SmoothVariants()) {
        SCOPED_TRACE("dim " + std::to_string(dim) + ", " + KindName(kind) + ", " + variant.name);
        ControllerModel model;
        PointMasses plant;
        MakeTrackingLoop(dim, kind, 0.0, model, plant);
        model.collision_potential = variant.collision;
        model.region_smoothing = variant.smoothing;
        for (int i = 0; i < 4; ++i) {
          model.gains[i].theta_hat0 = Vec2(plant.mass[i], plant.damping[i]);
          model.gains[i].beta_hat0 = 0.0;
          model.gains[i].k_s = 0.3;
        }
        const std::vector<double> beta(4, 0.0);
        const LoopResult res = RunLoop(model, plant, 1e-4, 20000, Order::kSemiImplicit, &beta);
        ASSERT_TRUE(res.finite);
        EXPECT_FALSE(res.ever_violated);
        EXPECT_LT(res.worst_lyapunov_increase, 1e-9);
        EXPECT_LT(res.lyapunov_last, 0.5 * res.lyapunov_first);
      }
    }
  }
}

// ---- actuator limits ----

TEST(Saturation, SaturateInput) {
  const Vec3 tau(3.0, -4.0, 0.0);  // |tau| = 5
  EXPECT_EQ(SaturateInput(tau, std::numeric_limits<double>::infinity()), tau);
  EXPECT_EQ(SaturateInput(tau, 5.0), tau);
  EXPECT_EQ(SaturateInput(tau, 7.0), tau);
  const Vec3 clipped = SaturateInput(tau, 2.0);
  EXPECT_NEAR(clipped.norm(), 2.0, 1e-15);
  EXPECT_LT((clipped - 0.4 * tau).norm(), 1e-15);  // same direction
  EXPECT_EQ(SaturateInput(Vec3::Zero(), 1.0), Vec3::Zero());
  for (const double limit : {1.0, 2.0, 5.0, 7.0})  // with |tau| given: the same, bit for bit
    EXPECT_EQ(SaturateInput(tau, limit, tau.norm()), SaturateInput(tau, limit));
  for (const SaturationMode mode : {SaturationMode::kNone, SaturationMode::kFreezeAdaptation})
    EXPECT_EQ(ParseSaturationMode(SaturationModeName(mode)), mode);
  EXPECT_THROW(ParseSaturationMode("freeze"), std::invalid_argument);
}

TEST(Saturation, AppliedInputAndFrozenAdaptation) {
  SplitMix64 rng(12);
  ControllerModel model = MakeModel(2, ControllerKind::kProposed, 6, Vec3(1.5, 1.2, 1.0));
  const Trajectory traj = MakeTrajectory(model, 1.0, rng);
  // unlimited: applied = commanded, bit for bit
  ControllerData free = MakeControllerData(model);
  ComputeTrackingTerms(model, 1.0, traj.X(1.0), traj.V(1.0), free);
  const ControllerData before = free;
  IntegrateAdaptiveLaws(model, 0.01, free);
  ComputeControlInput(model, free);
  // a limit between the robots' |tau|: some saturate, some do not
  std::vector<double> norms;
  for (const Vec3& tau : free.tau) norms.push_back(tau.norm());
  std::vector<double> sorted = norms;
  std::sort(sorted.begin(), sorted.end());
  const double limit = 0.5 * (sorted[2] + sorted[3]);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(free.tau_applied[i], free.tau[i]);
    EXPECT_EQ(free.saturated[i], 0);
  }
  for (const SaturationMode mode : {SaturationMode::kNone, SaturationMode::kFreezeAdaptation}) {
    SCOPED_TRACE(SaturationModeName(mode));
    ControllerModel limited = model;
    limited.saturation = mode;
    for (RobotGains& g : limited.gains) g.max_force = limit;
    ASSERT_NO_THROW(ValidateControllerModel(limited));
    ControllerData d = before;
    IntegrateAdaptiveLaws(limited, 0.01, d);
    ComputeControlInput(limited, d);
    int saturated = 0;
    for (int i = 0; i < 6; ++i) {
      const bool over = norms[i] > limit;
      saturated += over;
      EXPECT_EQ(d.delta[i], free.delta[i]);  // delta decays in every mode
      if (mode == SaturationMode::kNone || !over) {
        // the paper's step, the paper's input; the plant clips it
        EXPECT_EQ(d.theta_hat[i], free.theta_hat[i]);
        EXPECT_EQ(d.beta_hat[i], free.beta_hat[i]);
        EXPECT_EQ(d.tau[i], free.tau[i]);
        EXPECT_EQ(d.adaptation_frozen[i], 0);
      } else {
        // frozen: the estimates keep their step-k values, tau is computed with them
        EXPECT_EQ(d.adaptation_frozen[i], 1);
        EXPECT_EQ(d.theta_hat[i], before.theta_hat[i]);
        EXPECT_EQ(d.beta_hat[i], before.beta_hat[i]);
      }
      EXPECT_EQ(d.saturated[i], d.tau[i].norm() > limit ? 1 : 0);
      EXPECT_LE(d.tau_applied[i].norm(), limit * (1.0 + 1e-15));
      if (!d.saturated[i]) {
        EXPECT_EQ(d.tau_applied[i], d.tau[i]);
      } else {
        EXPECT_LT((d.tau_applied[i] - d.tau[i] * (limit / d.tau[i].norm())).norm(), 1e-12);
      }
    }
    EXPECT_EQ(saturated, 3);
  }
  ControllerModel bad = model;
  for (const double f : {0.0, -1.0, std::nan("")}) {
    bad.gains[4].max_force = f;
    ExpectInvalid(bad, "max_force must be positive", "robot 4");
  }
  bad = model;
  bad.region_smoothing_width = 0.0;
  ExpectInvalid(bad, "region_smoothing_width", "");
}

// Plain clipping winds the adaptive laws up: with a 2 N or 1 N limit (the unlimited peak is
// 29.5 N) the robots still reach the region, but beta_hat and theta_hat integrate errors the
// actuator cannot remove (robot 0's mass estimate even turns negative) and the controller then
// demands more: it saturates for most of the run. Freezing the adaptation while saturated keeps
// both estimates within their unlimited-run values and saturates an order of magnitude less.
TEST(SaturationLoop, PlainClippingWindsUpFreezingBoundsTheEstimates) {
  auto run = [](double limit, SaturationMode mode) {
    ControllerModel model;
    PointMasses plant;
    MakeTrackingLoop(2, ControllerKind::kProposed, 0.5, model, plant);
    model.saturation = mode;
    for (RobotGains& g : model.gains) g.max_force = limit;
    return RunLoop(model, plant, 1e-3, 40000);
  };
  const double inf = std::numeric_limits<double>::infinity();
  const LoopResult unlimited = run(inf, SaturationMode::kNone);
  ASSERT_TRUE(unlimited.finite);
  EXPECT_EQ(unlimited.saturated_steps, 0);
  EXPECT_EQ(unlimited.max_tau_applied, unlimited.max_tau);
  double previous_plain_beta = 0.0;
  for (const double limit : {2.0, 1.0}) {
    SCOPED_TRACE("max_force " + std::to_string(limit));
    const LoopResult plain = run(limit, SaturationMode::kNone);
    const LoopResult aware = run(limit, SaturationMode::kFreezeAdaptation);
    for (const LoopResult* res : {&plain, &aware}) {
      ASSERT_TRUE(res->finite);
      EXPECT_FALSE(res->ever_violated);
      EXPECT_GT(res->max_tau, 10.0 * limit);                   // commanded beyond the limit
      EXPECT_LE(res->max_tau_applied, limit * (1.0 + 1e-15));  // applied never
      EXPECT_GT(res->saturated_steps, 0);
      EXPECT_LE(res->final_max_row, 5e-3);  // both still reach the region
    }
    // windup: the estimates drift far beyond the unlimited run's
    EXPECT_GT(plain.max_beta_hat, 2.5 * unlimited.max_beta_hat);
    EXPECT_GT(plain.max_theta_hat, 2.0 * unlimited.max_theta_hat);
    EXPECT_LT(plain.data.theta_hat[0].x(), 0.0) << "robot 0's mass estimate (true 1.5 kg)";
    // and grow with the time spent saturated (a weaker actuator saturates longer)
    EXPECT_GT(plain.max_beta_hat, previous_plain_beta);
    previous_plain_beta = plain.max_beta_hat;
    // freezing: never beyond the unlimited run's estimates
    EXPECT_LE(aware.max_beta_hat, unlimited.max_beta_hat);
    EXPECT_LE(aware.max_theta_hat, unlimited.max_theta_hat);
    EXPECT_GT(aware.data.theta_hat[0].x(), 0.5);
    // and the wound-up plain law saturates for far longer
    EXPECT_GT(plain.saturated_steps, 5 * aware.saturated_steps);
  }
}

}  // namespace
}  // namespace rt
