// Tests for core/potentials: for both region potentials (ln cosh and quadratic) the force is
// the gradient of the potential and the Hessian the Jacobian of the force (central
// differences, away from the boundaries where the Hessian jumps), the potential vanishes
// inside; the ln cosh force is bounded by k_g |grad f| per row while the quadratic one grows
// with distance; LogCosh is accurate without overflow; and the collision potential's phi,
// phi' and Hessian match differences, vanish beyond R and are infinite at or inside r.
#include "core/potentials.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/region_metrics.h"
#include "core/region_motion.h"
#include "tests/core/test_util.h"

namespace rt {
namespace {

using testing::FdGradient;
using testing::FdJacobian;
using testing::RandomVec;
using testing::RelErr;

constexpr double kH = 1e-5;
constexpr double kTol = 1e-6;

struct NamedRegion {
  std::string name;
  Region region;
};

std::vector<NamedRegion> Regions() {
  std::vector<NamedRegion> out;
  Region ellipse;
  ellipse.dim = 2;
  ellipse.rows = {MakeEllipsoid(Vec3(0.5, -0.2, 0.0), Vec3(2.0, 1.0, 1.0))};
  out.push_back({"ellipse 2D", ellipse});
  Region capped;  // two rows that can be violated together
  capped.dim = 2;
  capped.rows = {MakeSuperellipsoid(Vec3::Zero(), Vec3(1.5, 1.0, 1.0), 4.0),
                 MakeHalfSpace(Vec3(0.0, 0.3, 0.0), Vec3(1.0, 1.0, 0.0), 0.2)};
  out.push_back({"superellipse and half-space 2D", capped});
  Region ring;
  ring.dim = 2;
  ring.rows = MakeAnnulus(Vec3(-0.3, 0.4, 0.0), Vec3(1.0, 0.8, 1.0), Vec3(2.5, 2.0, 1.0));
  out.push_back({"annulus 2D", ring});
  Region ellipsoid;
  ellipsoid.dim = 3;
  ellipsoid.rows = {MakeEllipsoid(Vec3(0.1, 0.2, -0.4), Vec3(1.0, 2.0, 1.5)),
                    MakeHalfSpace(Vec3::Zero(), Vec3(0.0, 1.0, 1.0), 0.5)};
  out.push_back({"ellipsoid and half-space 3D", ellipsoid});
  Region shell;
  shell.dim = 3;
  shell.rows = MakeAnnulus(Vec3::Zero(), Vec3(0.8, 0.8, 0.6), Vec3(2.0, 1.8, 1.5));
  shell.rows.push_back(MakeSuperellipsoid(Vec3(0.5, 0.0, 0.0), Vec3(2.0, 2.0, 2.0), 7.0));
  out.push_back({"shell and superellipsoid 3D", shell});
  return out;
}

/// Distance (in f) of T from every row's boundary f = 0 and from every superellipsoid centre.
bool AwayFromKinks(const Region& region, const Vec3& T, double margin) {
  for (const RegionRow& row : region.rows) {
    if (std::abs(RowValue(row, T, region.dim)) < margin) return false;
    if (row.shape != RowShape::kSuperellipsoid) continue;
    Vec3 offset = (T - row.centre).cwiseQuotient(row.semi_axes);
    ProjectToDim(region.dim, offset);
    if (offset.norm() < 0.1) return false;
  }
  return true;
}

TEST(RegionPotential, ForceIsGradientAndHessianIsJacobian) {
  SplitMix64 rng(2024);
  for (const RegionPotentialKind kind :
       {RegionPotentialKind::kLnCosh, RegionPotentialKind::kQuadratic}) {
    for (const NamedRegion& nr : Regions()) {
      SCOPED_TRACE(nr.name + (kind == RegionPotentialKind::kLnCosh ? ", ln cosh" : ", quadratic"));
      const Region& region = nr.region;
      const int dim = region.dim;
      const double k_g = 1.7;
      int inside = 0, outside = 0;
      while (inside < 15 || outside < 40) {
        const Vec3 T = RandomVec(rng, -5.0, 5.0, dim);
        if (!AwayFromKinks(region, T, 1e-3)) continue;
        const RegionPotentialEval e = EvaluateRegionPotential(region, kind, k_g, T);
        EXPECT_EQ(e.max_row, MaxRowValue(region, T));
        if (e.max_row <= 0.0) {
          if (inside >= 15) continue;
          ++inside;
          // inside: no potential, no force, no Hessian
          EXPECT_EQ(e.potential, 0.0);
          EXPECT_EQ(e.force, Vec3::Zero());
          EXPECT_EQ(e.hessian, Mat3::Zero());
          continue;
        }
        ++outside;
        EXPECT_GT(e.potential, 0.0);
        // the potential against its definition
        double expected = 0.0;
        for (const RegionRow& row : region.rows) {
          const double f = std::max(0.0, RowValue(row, T, dim));
          expected += kind == RegionPotentialKind::kLnCosh ? k_g * std::log(std::cosh(f))
                                                           : 0.5 * k_g * f * f;
        }
        EXPECT_NEAR(e.potential, expected, 1e-12 * std::max(1.0, expected));
        const Vec3 force_fd = FdGradient(
            [&](const Vec3& p) { return EvaluateRegionPotential(region, kind, k_g, p).potential; },
            T, dim, kH);
        const Mat3 hess_fd = FdJacobian(
            [&](const Vec3& p) { return EvaluateRegionPotential(region, kind, k_g, p).force; }, T,
            dim, kH);
        EXPECT_LT(RelErr(e.force, force_fd), kTol) << "T = " << T.transpose();
        EXPECT_LT(RelErr(e.hessian, hess_fd), kTol) << "T = " << T.transpose() << "\n"
                                                    << e.hessian << "\nvs FD\n"
                                                    << hess_fd;
        if (dim == 2) {
          EXPECT_EQ(e.force.z(), 0.0);
          EXPECT_EQ(e.hessian.row(2).cwiseAbs().maxCoeff(), 0.0);
          EXPECT_EQ(e.hessian.col(2).cwiseAbs().maxCoeff(), 0.0);
        }
      }
    }
  }
}

TEST(RegionPotential, ForceIsContinuousAcrossTheBoundary) {
  // the force vanishes on f = 0 from outside; only the Hessian jumps (by k_g grad f grad f^T)
  Region region;
  region.dim = 2;
  region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(2.0, 1.0, 1.0))};
  for (const RegionPotentialKind kind :
       {RegionPotentialKind::kLnCosh, RegionPotentialKind::kQuadratic}) {
    const Vec3 just_out(2.0 + 1e-9, 0.0, 0.0), just_in(2.0 - 1e-9, 0.0, 0.0);
    const RegionPotentialEval out = EvaluateRegionPotential(region, kind, 3.0, just_out);
    const RegionPotentialEval in = EvaluateRegionPotential(region, kind, 3.0, just_in);
    EXPECT_LT(out.force.norm(), 1e-8);
    EXPECT_EQ(in.force, Vec3::Zero());
    // Hessian jump: k_g grad f grad f^T with grad f = (1/2, 0)
    EXPECT_NEAR(out.hessian(0, 0), 3.0 * 0.25, 1e-8);
    EXPECT_EQ(in.hessian(0, 0), 0.0);
  }
}

TEST(RegionPotential, LnCoshForceIsBoundedQuadraticGrows) {
  Region region;
  region.dim = 2;
  region.rows = {MakeEllipsoid(Vec3(1.0, 1.0, 0.0), Vec3(2.0, 0.5, 1.0))};
  const double k_g = 2.0;
  SplitMix64 rng(77);
  for (int k = 0; k < 20; ++k) {
    const double angle = rng.Uniform(0.0, 2.0 * std::numbers::pi);
    const Vec3 dir(std::cos(angle), std::sin(angle), 0.0);
    double previous_quadratic = 0.0;
    for (double distance : {5.0, 20.0, 100.0, 1e3, 1e5}) {
      const Vec3 T = region.rows[0].centre + distance * dir;
      const RowEval f = EvaluateRow(region.rows[0], T, 2);
      const double cap = k_g * f.gradient.norm();
      const double lncosh =
          EvaluateRegionPotential(region, RegionPotentialKind::kLnCosh, k_g, T).force.norm();
      const double quadratic =
          EvaluateRegionPotential(region, RegionPotentialKind::kQuadratic, k_g, T).force.norm();
      // ln cosh: bounded by k_g |grad f| and saturating to it far away
      EXPECT_LE(lncosh, cap * (1.0 + 1e-15));
      if (distance >= 20.0) {
        EXPECT_GT(lncosh, 0.99 * cap);
      }
      // quadratic: k_g f |grad f|, growing linearly with the distance
      EXPECT_NEAR(quadratic, cap * f.value, 1e-9 * quadratic);
      EXPECT_GT(quadratic, previous_quadratic * 3.0);
      previous_quadratic = quadratic;
    }
    EXPECT_GT(previous_quadratic, 1e4);
  }
  // with two violated rows the bound is the sum of the rows' caps
  Region two;
  two.dim = 3;
  two.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(1.0, 1.0, 1.0)),
              MakeHalfSpace(Vec3::Zero(), Vec3(0.0, 0.0, 1.0), 0.0)};
  for (double distance : {3.0, 30.0, 3000.0}) {
    const Vec3 T = distance * Vec3(0.3, 0.4, 1.0).normalized();
    double cap = 0.0;
    for (const RegionRow& row : two.rows) cap += k_g * EvaluateRow(row, T, 3).gradient.norm();
    EXPECT_LE(EvaluateRegionPotential(two, RegionPotentialKind::kLnCosh, k_g, T).force.norm(),
              cap * (1.0 + 1e-15));
    EXPECT_GT(EvaluateRegionPotential(two, RegionPotentialKind::kQuadratic, k_g, T).force.norm(),
              0.5 * (distance - 1.0) * k_g);
  }
}

TEST(RegionPotential, LogCosh) {
  for (double x : {0.0, 1e-8, 0.3, -0.7, 2.0, -5.5, 15.0}) {
    EXPECT_NEAR(LogCosh(x), std::log(std::cosh(x)), 1e-15 * std::max(1.0, std::abs(x)))
        << "x = " << x;
  }
  EXPECT_EQ(LogCosh(0.0), 0.0);
  // large arguments: no overflow, ln cosh x = |x| - ln 2 + O(e^-2x)
  for (double x : {800.0, -800.0, 1e6, 1e300}) {
    EXPECT_TRUE(std::isfinite(LogCosh(x))) << x;
    EXPECT_NEAR(LogCosh(x), std::abs(x) - std::log(2.0), 1e-12 * std::abs(x));
  }
  EXPECT_TRUE(std::isinf(std::log(std::cosh(800.0))));  // why LogCosh exists
  // small arguments: x^2 / 2 (the formula cancels near 0: absolute error ~ 1e-16)
  EXPECT_NEAR(LogCosh(1e-4), 0.5e-8, 1e-15);
  EXPECT_GE(LogCosh(1e-4), 0.0);
  // derivative is tanh
  for (double x : {-3.0, -0.2, 0.5, 4.0}) {
    EXPECT_NEAR((LogCosh(x + kH) - LogCosh(x - kH)) / (2.0 * kH), std::tanh(x), 1e-9);
  }
}

// ---- collision potential ----

const CollisionGains kGains{2.5, 1.2, 0.4};  // k_p, R, r

double U_of_u(const CollisionGains& g, const Vec3& u) {
  return CollisionPotential(g, u.squaredNorm());
}
Vec3 Grad_of_u(const CollisionGains& g, const Vec3& u) {
  return CollisionPhi(g, u.squaredNorm()) * u;
}

TEST(RegionPotential, WorldDistanceIsRegionWorldDistanceBitForBit) {
  // the distance the controller takes from its own row evaluations against the metric's
  // function, in a rotated, stretched and sheared frame, for both kinds and both smoothings
  SplitMix64 rng(77);
  for (const NamedRegion& nr : Regions()) {
    SCOPED_TRACE(nr.name);
    const int dim = nr.region.dim;
    RegionMotion motion;
    motion.dim = dim;
    motion.rotation_angle = TimeFunction::Ramp(0.3, 0.2);
    if (dim == 3) motion.rotation_axis = Vec3(1.0, 2.0, 2.0) / 3.0;
    motion.scale = {TimeFunction::Constant(1.4), TimeFunction::Constant(0.7),
                    TimeFunction::Constant(1.1)};
    motion.shear[0] = TimeFunction::Constant(0.25);
    motion.origin[0] = TimeFunction::Ramp(0.5, 0.1);
    const RegionFrame frame = EvaluateMotion(motion, 1.3);
    int outside = 0;
    for (int k = 0; k < 300; ++k) {
      const Vec3 x = RandomVec(rng, -5.0, 5.0, dim);
      const Vec3 dx = x - frame.origin;
      const Vec3 T = frame.A * dx;
      const double want = RegionWorldDistance(nr.region, frame, x);
      outside += want > 0.0;
      for (const RegionPotentialKind kind :
           {RegionPotentialKind::kLnCosh, RegionPotentialKind::kQuadratic})
        for (const RegionSmoothing smoothing :
             {RegionSmoothing::kPaper, RegionSmoothing::kCubicBlend}) {
          const RegionPotentialEval e =
              EvaluateRegionPotential(nr.region, kind, 2.0, T, smoothing, 0.1, &frame.A);
          EXPECT_EQ(std::bit_cast<uint64_t>(e.world_distance), std::bit_cast<uint64_t>(want));
          // without the transform the rest is the same, and no distance
          const RegionPotentialEval plain =
              EvaluateRegionPotential(nr.region, kind, 2.0, T, smoothing, 0.1);
          EXPECT_EQ(plain.world_distance, 0.0);
          EXPECT_EQ(plain.potential, e.potential);
          EXPECT_EQ(plain.force, e.force);
          EXPECT_EQ(plain.hessian, e.hessian);
          EXPECT_EQ(plain.max_row, e.max_row);
        }
    }
    EXPECT_GT(outside, 20);
  }
}

TEST(CollisionPotential, OneEvaluationGivesTheThreeFunctions) {
  // EvaluateCollisionTerms (the controller's per-pair call) against U, phi and phi', and phi
  // against central differences of U (phi = 2 dU/dq), for both kinds across (r^2, R^2)
  for (const CollisionPotentialKind kind :
       {CollisionPotentialKind::kPaper, CollisionPotentialKind::kSmooth}) {
    const CollisionGains g{0.7, 1.2, 0.4, kind};
    for (int k = 1; k < 200; ++k) {
      const double q = g.r * g.r + (g.R * g.R - g.r * g.r) * k / 200.0;
      const CollisionTerms c = EvaluateCollisionTerms(g, q);
      EXPECT_EQ(c.potential, CollisionPotential(g, q));
      EXPECT_EQ(c.phi, CollisionPhi(g, q));
      EXPECT_EQ(c.phi_prime, CollisionPhiDerivative(g, q));
      const double h = 1e-7;
      const double dU = (CollisionPotential(g, q + h) - CollisionPotential(g, q - h)) / (2.0 * h);
      EXPECT_LT(RelErr(c.phi, 2.0 * dU), 1e-5) << q;
    }
  }
}

TEST(CollisionPotential, PhiIsGradientOverU) {
  SplitMix64 rng(31);
  for (const int dim : {2, 3}) {
    for (int k = 0; k < 200; ++k) {
      // random direction, distance strictly inside (r, R)
      Vec3 dir = RandomVec(rng, -1.0, 1.0, dim);
      if (dir.norm() < 0.1) continue;
      dir.normalize();
      const double d = rng.Uniform(kGains.r + 0.03, kGains.R - 0.01);
      const Vec3 u = d * dir;
      const Vec3 grad_fd =
          FdGradient([&](const Vec3& p) { return U_of_u(kGains, p); }, u, dim, 1e-6);
      const Vec3 grad = Grad_of_u(kGains, u);
      EXPECT_LT(RelErr(grad, grad_fd), kTol) << "d = " << d;
      // repulsive: the gradient points towards the other robot (phi < 0)
      EXPECT_LT(CollisionPhi(kGains, d * d), 0.0);
      EXPECT_GT(CollisionPotential(kGains, d * d), 0.0);
    }
  }
}

TEST(CollisionPotential, PhiDerivativeMatchesDifferences) {
  const double r2 = kGains.r * kGains.r, R2 = kGains.R * kGains.R;
  for (int k = 1; k < 50; ++k) {
    const double q = r2 + (R2 - r2) * (0.02 + 0.96 * k / 50.0);
    const double h = 1e-6;
    const double fd = (CollisionPhi(kGains, q + h) - CollisionPhi(kGains, q - h)) / (2.0 * h);
    EXPECT_NEAR(CollisionPhiDerivative(kGains, q), fd, 1e-6 * std::max(1.0, std::abs(fd)))
        << "q = " << q;
    // phi = 2 dU/dq
    const double dU =
        (CollisionPotential(kGains, q + h) - CollisionPotential(kGains, q - h)) / (2.0 * h);
    EXPECT_NEAR(CollisionPhi(kGains, q), 2.0 * dU, 1e-6 * std::max(1.0, std::abs(dU)));
  }
}

TEST(CollisionPotential, HessianMatchesDifferences) {
  SplitMix64 rng(8);
  for (const int dim : {2, 3}) {
    for (int k = 0; k < 100; ++k) {
      Vec3 dir = RandomVec(rng, -1.0, 1.0, dim);
      if (dir.norm() < 0.1) continue;
      dir.normalize();
      const double d = rng.Uniform(kGains.r + 0.03, kGains.R - 0.01);
      const Vec3 u = d * dir;
      const double q = u.squaredNorm();
      Mat3 hess = CollisionPhi(kGains, q) * Mat3::Identity() +
                  2.0 * CollisionPhiDerivative(kGains, q) * u * u.transpose();
      ProjectToDim(dim, hess);
      const Mat3 hess_fd =
          FdJacobian([&](const Vec3& p) { return Grad_of_u(kGains, p); }, u, dim, 1e-6);
      EXPECT_LT(RelErr(hess, hess_fd), kTol) << "d = " << d << "\n" << hess << "\nvs\n" << hess_fd;
    }
  }
}

TEST(CollisionPotential, ClosedForm) {
  // U = k_p ((q - R^2)/(q - r^2))^2 at q = 0.64: (0.64 - 1.44)/(0.64 - 0.16) = -5/3
  const double q = 0.64;
  EXPECT_NEAR(CollisionPotential(kGains, q), 2.5 * 25.0 / 9.0, 1e-13);
  EXPECT_NEAR(CollisionPhi(kGains, q),
              4.0 * 2.5 * (1.44 - 0.16) * (0.64 - 1.44) / std::pow(0.48, 3), 1e-12);
}

TEST(CollisionPotential, ZeroBeyondRInfiniteInsideR) {
  const double r2 = kGains.r * kGains.r, R2 = kGains.R * kGains.R;
  for (double q : {R2, R2 * (1.0 + 1e-12), 2.0 * R2, 1e6}) {
    EXPECT_EQ(CollisionPotential(kGains, q), 0.0) << q;
    EXPECT_EQ(CollisionPhi(kGains, q), 0.0) << q;
    EXPECT_EQ(CollisionPhiDerivative(kGains, q), 0.0) << q;
  }
  for (double q : {r2, 0.5 * r2, 0.0}) {
    EXPECT_EQ(CollisionPotential(kGains, q), std::numeric_limits<double>::infinity()) << q;
    // outside the domain the force terms are zero (the controller flags the violation)
    EXPECT_EQ(CollisionPhi(kGains, q), 0.0) << q;
    EXPECT_EQ(CollisionPhiDerivative(kGains, q), 0.0) << q;
  }
  // C1 at R: U and phi tend to zero from inside; U blows up towards r
  EXPECT_LT(CollisionPotential(kGains, R2 * (1.0 - 1e-6)), 1e-10);
  EXPECT_LT(std::abs(CollisionPhi(kGains, R2 * (1.0 - 1e-6))), 1e-4);
  EXPECT_GT(CollisionPotential(kGains, r2 * (1.0 + 1e-6)), 1e10);
  // monotone decreasing on (r^2, R^2)
  double previous = std::numeric_limits<double>::infinity();
  for (int k = 1; k < 100; ++k) {
    const double u = CollisionPotential(kGains, r2 + (R2 - r2) * k / 100.0);
    EXPECT_LT(u, previous);
    previous = u;
  }
}

}  // namespace
}  // namespace rt

// ---- smooth (C2) variants ----

namespace rt {
namespace {
// (the helpers above: same anonymous namespace)

const CollisionGains kSmoothGains{2.5, 1.2, 0.4, CollisionPotentialKind::kSmooth};

TEST(SmoothCollisionPotential, PhiAndPhiDerivativeMatchDifferences) {
  const double r2 = kSmoothGains.r * kSmoothGains.r, R2 = kSmoothGains.R * kSmoothGains.R;
  for (int k = 1; k < 50; ++k) {
    const double q = r2 + (R2 - r2) * (0.02 + 0.96 * k / 50.0);
    const double h = 1e-6;
    const double dphi =
        (CollisionPhi(kSmoothGains, q + h) - CollisionPhi(kSmoothGains, q - h)) / (2.0 * h);
    EXPECT_NEAR(CollisionPhiDerivative(kSmoothGains, q), dphi, 1e-6 * std::max(1.0, std::abs(dphi)))
        << "q = " << q;
    const double dU =
        (CollisionPotential(kSmoothGains, q + h) - CollisionPotential(kSmoothGains, q - h)) /
        (2.0 * h);
    EXPECT_NEAR(CollisionPhi(kSmoothGains, q), 2.0 * dU, 1e-6 * std::max(1.0, std::abs(dU)));
    // the smooth potential is the paper's times (R^2 - q) / (R^2 - r^2)
    CollisionGains paper = kSmoothGains;
    paper.kind = CollisionPotentialKind::kPaper;
    EXPECT_NEAR(CollisionPotential(kSmoothGains, q),
                CollisionPotential(paper, q) * (R2 - q) / (R2 - r2),
                1e-13 * CollisionPotential(paper, q));
  }
}

TEST(SmoothCollisionPotential, GradientAndHessianMatchDifferences) {
  SplitMix64 rng(81);
  for (const int dim : {2, 3}) {
    for (int k = 0; k < 100; ++k) {
      Vec3 dir = RandomVec(rng, -1.0, 1.0, dim);
      if (dir.norm() < 0.1) continue;
      dir.normalize();
      const double d = rng.Uniform(kSmoothGains.r + 0.03, kSmoothGains.R - 0.01);
      const Vec3 u = d * dir;
      const double q = u.squaredNorm();
      const Vec3 grad_fd =
          FdGradient([&](const Vec3& p) { return U_of_u(kSmoothGains, p); }, u, dim, 1e-6);
      EXPECT_LT(RelErr(Grad_of_u(kSmoothGains, u), grad_fd), kTol) << "d = " << d;
      Mat3 hess = CollisionPhi(kSmoothGains, q) * Mat3::Identity() +
                  2.0 * CollisionPhiDerivative(kSmoothGains, q) * u * u.transpose();
      ProjectToDim(dim, hess);
      const Mat3 hess_fd =
          FdJacobian([&](const Vec3& p) { return Grad_of_u(kSmoothGains, p); }, u, dim, 1e-6);
      EXPECT_LT(RelErr(hess, hess_fd), kTol) << "d = " << d;
      // repulsive, positive
      EXPECT_LT(CollisionPhi(kSmoothGains, q), 0.0);
      EXPECT_GT(CollisionPotential(kSmoothGains, q), 0.0);
    }
  }
}

TEST(SmoothCollisionPotential, HessianIsContinuousAtRWhereThePapersJumps) {
  const double R2 = kSmoothGains.R * kSmoothGains.R, r2 = kSmoothGains.r * kSmoothGains.r;
  CollisionGains paper = kSmoothGains;
  paper.kind = CollisionPotentialKind::kPaper;
  const Vec3 dir = Vec3(0.6, 0.8, 0.0);
  auto hessian = [&](const CollisionGains& g, double q) {
    const Vec3 u = std::sqrt(q) * dir;
    return Mat3(CollisionPhi(g, q) * Mat3::Identity() +
                2.0 * CollisionPhiDerivative(g, q) * u * u.transpose());
  };
  for (const double eps : {1e-4, 1e-6, 1e-8}) {
    const double inside = R2 * (1.0 - eps), outside = R2 * (1.0 + eps);
    // smooth: U, phi, phi' and the Hessian all tend to zero at R from inside (zero outside)
    EXPECT_LT(CollisionPotential(kSmoothGains, inside), 1e3 * eps * eps * eps);
    EXPECT_LT(std::abs(CollisionPhi(kSmoothGains, inside)), 1e3 * eps * eps);
    EXPECT_LT(std::abs(CollisionPhiDerivative(kSmoothGains, inside)), 1e3 * eps);
    EXPECT_LT(hessian(kSmoothGains, inside).norm(), 1e3 * eps);
    EXPECT_EQ(hessian(kSmoothGains, outside).norm(), 0.0);
    // paper: phi'(R^2) = 4 k_p (R^2 - r^2)^2 / (R^2 - r^2)^4 != 0, the Hessian jumps
    const double jump = 4.0 * paper.k_p / ((R2 - r2) * (R2 - r2));
    EXPECT_NEAR(CollisionPhiDerivative(paper, inside), jump, 1e-3 * jump);
    EXPECT_GT(hessian(paper, inside).norm(), 0.5 * 2.0 * jump * R2);
  }
}

TEST(SmoothCollisionPotential, SameBarrierAtRZeroBeyondR) {
  const double r2 = kSmoothGains.r * kSmoothGains.r, R2 = kSmoothGains.R * kSmoothGains.R;
  CollisionGains paper = kSmoothGains;
  paper.kind = CollisionPotentialKind::kPaper;
  // the barrier: U_smooth / U_paper -> 1 as q -> r^2, and both -> infinity
  for (const double eps : {1e-3, 1e-6, 1e-9}) {
    const double q = r2 + eps * (R2 - r2);
    EXPECT_NEAR(CollisionPotential(kSmoothGains, q) / CollisionPotential(paper, q), 1.0, 2.0 * eps);
  }
  EXPECT_GT(CollisionPotential(kSmoothGains, r2 * (1.0 + 1e-6)), 1e10);
  for (double q : {R2, R2 * (1.0 + 1e-12), 2.0 * R2}) {
    EXPECT_EQ(CollisionPotential(kSmoothGains, q), 0.0);
    EXPECT_EQ(CollisionPhi(kSmoothGains, q), 0.0);
    EXPECT_EQ(CollisionPhiDerivative(kSmoothGains, q), 0.0);
  }
  for (double q : {r2, 0.5 * r2, 0.0}) {
    EXPECT_EQ(CollisionPotential(kSmoothGains, q), std::numeric_limits<double>::infinity());
    EXPECT_EQ(CollisionPhi(kSmoothGains, q), 0.0);
    EXPECT_EQ(CollisionPhiDerivative(kSmoothGains, q), 0.0);
  }
  double previous = std::numeric_limits<double>::infinity();
  for (int k = 1; k < 100; ++k) {
    const double u = CollisionPotential(kSmoothGains, r2 + (R2 - r2) * k / 100.0);
    EXPECT_LT(u, previous);
    previous = u;
  }
}

TEST(SmoothCollisionPotential, Names) {
  for (const auto kind : {CollisionPotentialKind::kPaper, CollisionPotentialKind::kSmooth})
    EXPECT_EQ(ParseCollisionPotential(CollisionPotentialName(kind)), kind);
  EXPECT_THROW(ParseCollisionPotential("Smooth"), std::invalid_argument);
  for (const auto s : {RegionSmoothing::kPaper, RegionSmoothing::kCubicBlend})
    EXPECT_EQ(ParseRegionSmoothing(RegionSmoothingName(s)), s);
  EXPECT_THROW(ParseRegionSmoothing("cubic"), std::invalid_argument);
}

TEST(SmoothRamp, DerivativesMatchDifferencesAndAreContinuous) {
  const double w = 0.3, h = 1e-6;
  for (int k = 1; k < 80; ++k) {
    const double f = 2.0 * w * k / 80.0;
    if (std::abs(f - w) < 1e-3) continue;
    const SmoothRamp r = EvaluateSmoothRamp(f, w);
    const SmoothRamp p = EvaluateSmoothRamp(f + h, w), m = EvaluateSmoothRamp(f - h, w);
    EXPECT_NEAR(r.slope, (p.value - m.value) / (2.0 * h), 1e-8) << f;
    EXPECT_NEAR(r.curvature, (p.slope - m.slope) / (2.0 * h), 1e-7) << f;
    EXPECT_GE(r.slope, 0.0);
    EXPECT_LE(r.slope, 1.0);
  }
  // at f = 0: h = h' = 0 (h'' = 2/w is multiplied by G'(0) = 0 in the potential, so G(h) is
  // C2 there); at f = w: h, h', h'' continuous
  const SmoothRamp zero = EvaluateSmoothRamp(1e-9, w);
  EXPECT_LT(zero.value, 1e-17);
  EXPECT_LT(zero.slope, 1e-8);
  EXPECT_NEAR(zero.curvature, 2.0 / w, 1e-7);
  const SmoothRamp below = EvaluateSmoothRamp(w * (1.0 - 1e-9), w);
  const SmoothRamp above = EvaluateSmoothRamp(w * (1.0 + 1e-9), w);
  EXPECT_NEAR(below.value, above.value, 1e-9);
  EXPECT_NEAR(below.slope, above.slope, 1e-8);
  EXPECT_NEAR(below.curvature, above.curvature, 1e-7);
  EXPECT_EQ(EvaluateSmoothRamp(-0.5, w).value, 0.0);
  EXPECT_EQ(EvaluateSmoothRamp(5.0, w).value, 5.0 - w / 3.0);
}

TEST(SmoothRegionPotential, ForceIsGradientAndHessianIsJacobian) {
  SplitMix64 rng(4048);
  const double width = 0.2;
  for (const RegionPotentialKind kind :
       {RegionPotentialKind::kLnCosh, RegionPotentialKind::kQuadratic}) {
    for (const NamedRegion& nr : Regions()) {
      SCOPED_TRACE(nr.name + (kind == RegionPotentialKind::kLnCosh ? ", ln cosh" : ", quadratic"));
      const Region& region = nr.region;
      const int dim = region.dim;
      const double k_g = 1.7;
      int outside = 0, in_band = 0;
      while (outside < 40 || in_band < 10) {
        // half the samples near the boundary, in the blend band 0 < f < w
        const Vec3 T = RandomVec(rng, -5.0, 5.0, dim);
        if (!AwayFromKinks(region, T, 1e-3)) continue;
        bool near_w = false, band = false;
        for (const RegionRow& row : region.rows) {
          const double f = RowValue(row, T, dim);
          near_w = near_w || std::abs(f - width) < 1e-3;
          band = band || (f > 0.0 && f < width);
        }
        if (near_w) continue;
        const RegionPotentialEval e =
            EvaluateRegionPotential(region, kind, k_g, T, RegionSmoothing::kCubicBlend, width);
        if (e.max_row <= 0.0) {
          EXPECT_EQ(e.potential, 0.0);
          EXPECT_EQ(e.force, Vec3::Zero());
          EXPECT_EQ(e.hessian, Mat3::Zero());
          continue;
        }
        if (!band && outside >= 40) continue;
        ++outside;
        if (band) ++in_band;
        auto eval = [&](const Vec3& p) {
          return EvaluateRegionPotential(region, kind, k_g, p, RegionSmoothing::kCubicBlend, width);
        };
        const Vec3 force_fd =
            FdGradient([&](const Vec3& p) { return eval(p).potential; }, T, dim, kH);
        const Mat3 hess_fd = FdJacobian([&](const Vec3& p) { return eval(p).force; }, T, dim, kH);
        EXPECT_LT(RelErr(e.force, force_fd), kTol) << "T = " << T.transpose();
        EXPECT_LT(RelErr(e.hessian, hess_fd), kTol) << "T = " << T.transpose();
        // the ln cosh force stays bounded by k_g |grad f| per row (h' <= 1, tanh < 1)
        if (kind == RegionPotentialKind::kLnCosh) {
          double cap = 0.0;
          for (const RegionRow& row : region.rows)
            if (RowValue(row, T, dim) > 0.0) cap += k_g * EvaluateRow(row, T, dim).gradient.norm();
          EXPECT_LE(e.force.norm(), cap * (1.0 + 1e-12));
        }
      }
    }
  }
}

TEST(SmoothRegionPotential, HessianIsContinuousAcrossTheBoundary) {
  Region region;
  region.dim = 2;
  region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(2.0, 1.0, 1.0))};
  for (const RegionPotentialKind kind :
       {RegionPotentialKind::kLnCosh, RegionPotentialKind::kQuadratic}) {
    const Vec3 just_out(2.0 + 1e-9, 0.0, 0.0), just_in(2.0 - 1e-9, 0.0, 0.0);
    const RegionPotentialEval out =
        EvaluateRegionPotential(region, kind, 3.0, just_out, RegionSmoothing::kCubicBlend, 0.1);
    const RegionPotentialEval in =
        EvaluateRegionPotential(region, kind, 3.0, just_in, RegionSmoothing::kCubicBlend, 0.1);
    EXPECT_LT(out.force.norm(), 1e-15);
    EXPECT_LT(out.hessian.norm(), 1e-6);  // the paper's jumps by 3 * 0.25 here
    EXPECT_EQ(in.hessian, Mat3::Zero());
    // the paper's smoothing through the new overload is the old function, bit for bit
    const RegionPotentialEval paper =
        EvaluateRegionPotential(region, kind, 3.0, just_out, RegionSmoothing::kPaper, 0.1);
    const RegionPotentialEval old = EvaluateRegionPotential(region, kind, 3.0, just_out);
    EXPECT_EQ(paper.hessian, old.hessian);
    EXPECT_EQ(paper.force, old.force);
    EXPECT_NEAR(paper.hessian(0, 0), 0.75, 1e-8);
    // across f = w (world x = 2 (1 + w)) the Hessian is continuous too
    const double x_w = 2.0 * 1.1;
    const RegionPotentialEval below = EvaluateRegionPotential(
        region, kind, 3.0, Vec3(x_w - 1e-9, 0.0, 0.0), RegionSmoothing::kCubicBlend, 0.1);
    const RegionPotentialEval above = EvaluateRegionPotential(
        region, kind, 3.0, Vec3(x_w + 1e-9, 0.0, 0.0), RegionSmoothing::kCubicBlend, 0.1);
    EXPECT_LT((below.hessian - above.hessian).norm(), 1e-7);
    // far away the ln cosh force is the paper's shifted by w/3
    if (kind == RegionPotentialKind::kLnCosh) {
      const Vec3 far(8.0, 0.0, 0.0);  // f = 3
      const RegionPotentialEval s =
          EvaluateRegionPotential(region, kind, 3.0, far, RegionSmoothing::kCubicBlend, 0.1);
      EXPECT_NEAR(s.force.x(), 3.0 * std::tanh(3.0 - 0.1 / 3.0) * 0.5, 1e-12);
    }
  }
}

}  // namespace
}  // namespace rt
