#pragma once
/// Region and collision potentials (docs/controller.md, "3. Region potentials" and
/// "4. Collision potential").
///
///   proposed (ln cosh):  P_G = sum_l k_g ln cosh(max(0, f_l))
///                        dxi = sum_{f_l>0} k_g tanh(f_l) grad f_l
///                        H_P = sum_{f_l>0} k_g (sech^2 f_l grad f_l grad f_l^T + tanh f_l Hess
///                        f_l)
///   conventional:        P_G = sum_l (k_g/2) max(0, f_l)^2
///                        dxi = sum_{f_l>0} k_g f_l grad f_l
///                        H_P = sum_{f_l>0} k_g (grad f_l grad f_l^T + f_l Hess f_l)
///   collision (u = T_i - T_j, q = |u|^2, r^2 < q < R^2):
///                        U_ij = k_p ((q - R^2) / (q - r^2))^2,  grad_u U = phi(q) u,
///                        Hess_u U = phi(q) I + 2 phi'(q) u u^T
///
/// Smooth (C2) variants, selectable, default the paper's (docs/smooth_potentials.md):
///   collision kSmooth:   U_ij = k_p (R^2 - q)^3 / ((R^2 - r^2)(q - r^2)^2)
///                        (the paper's U times (R^2 - q)/(R^2 - r^2): same barrier at r,
///                        same support R, and U, phi, phi' all vanish at q = R^2)
///   region kCubicBlend:  every row's f enters through the C2 ramp h(f) of width w,
///                        h = w (u^2 - u^3/3) with u = f/w on [0, w], h = f - w/3 beyond;
///                        P_G = sum_l k_g G(h(f_l)) with G = ln cosh (proposed) or x^2/2
///                        (conventional), so value, force and Hessian vanish at f = 0.
#include <string>

#include "core/region.h"
#include "core/types.h"

namespace rt {

enum class RegionPotentialKind {
  kLnCosh,     ///< the paper's proposed potential
  kQuadratic,  ///< the conventional potential of Cheah et al. 2009
};

/// Region potential P_G^i, force dxi_i = grad_T P_G^i and Hessian H_P at T.
struct RegionPotentialEval {
  double potential = 0.0;
  Vec3 force = Vec3::Zero();    ///< dxi_i (paper's Delta xi_i)
  Mat3 hessian = Mat3::Zero();  ///< d dxi_i / dT
  double max_row = 0.0;         ///< max_l f_l(T - c_l): <= 0 inside
  /// RegionWorldDistance (core/region_metrics.h) at this point, m, when the evaluation was
  /// given the transform A; 0 inside (and when not asked for)
  double world_distance = 0.0;
};

RegionPotentialEval EvaluateRegionPotential(const Region& region, RegionPotentialKind kind,
                                            double k_g, const Vec3& T);

/// How a row's violation f > 0 enters the region potential.
enum class RegionSmoothing {
  kPaper,       ///< G(max(0, f)): the Hessian jumps by k_g G''(0) grad f grad f^T at f = 0
  kCubicBlend,  ///< G(h(f)) with the ramp h of width w (h' a quadratic blend): C2 across f = 0
};

/// "paper" or "cubic_blend".
std::string RegionSmoothingName(RegionSmoothing smoothing);
/// Parses a region smoothing name; throws std::invalid_argument on anything else.
RegionSmoothing ParseRegionSmoothing(const std::string& name);

/// The ramp h(f) of width w > 0 and its first two derivatives (zero for f <= 0).
struct SmoothRamp {
  double value = 0.0, slope = 0.0, curvature = 0.0;  ///< h, h', h''
};
SmoothRamp EvaluateSmoothRamp(double f, double width);

/// As above with a selectable smoothing; kPaper is bit-identical to the overload above.
/// `width` (units of f, > 0) is used by kCubicBlend only. With `distance_A` (A = Abar^-1 of the
/// frame T was taken in) it also fills world_distance from the same row evaluations.
RegionPotentialEval EvaluateRegionPotential(const Region& region, RegionPotentialKind kind,
                                            double k_g, const Vec3& T, RegionSmoothing smoothing,
                                            double width, const Mat3* distance_A = nullptr);

/// ln cosh(x), accurate for large |x| (no overflow).
double LogCosh(double x);

enum class CollisionPotentialKind {
  kPaper,   ///< k_p ((q - R^2)/(q - r^2))^2: C1 at q = R^2 (phi'(R^2) != 0, the Hessian jumps)
  kSmooth,  ///< k_p (R^2 - q)^3 / ((R^2 - r^2)(q - r^2)^2): C2 at q = R^2
};

/// "paper" or "smooth".
std::string CollisionPotentialName(CollisionPotentialKind kind);
/// Parses a collision potential name; throws std::invalid_argument on anything else.
CollisionPotentialKind ParseCollisionPotential(const std::string& name);

/// Gains of the collision potential (T-space radii).
struct CollisionGains {
  double k_p = 1.0;  ///< k_p > 0
  double R = 1.0;    ///< sensing radius R > r
  double r = 0.5;    ///< safe distance r > 0
  CollisionPotentialKind kind = CollisionPotentialKind::kPaper;
};

/// U, phi and phi' of one pair inside the domain r^2 < q < R^2, in one evaluation: the
/// arithmetic of the three functions below, which use it (so the controller's per-pair loop
/// computes R^2, r^2 and q - r^2 once).
struct CollisionTerms {
  double potential = 0.0;  ///< U_ij(q)
  double phi = 0.0;        ///< phi(q) = 2 dU/dq
  double phi_prime = 0.0;  ///< phi'(q)
};
inline CollisionTerms EvaluateCollisionTerms(const CollisionGains& g, double q) {
  const double R2 = g.R * g.R, r2 = g.r * g.r;
  const double d = q - r2;
  CollisionTerms out;
  if (g.kind == CollisionPotentialKind::kSmooth) {
    const double w = R2 - q;
    out.potential = g.k_p * w * w * w / ((R2 - r2) * d * d);
    out.phi = -2.0 * g.k_p * w * w * (3.0 * d + 2.0 * w) / ((R2 - r2) * d * d * d);
    out.phi_prime = 12.0 * g.k_p * (R2 - r2) * (R2 - q) / (d * d * d * d);
    return out;
  }
  const double w = (q - R2) / (q - r2);
  out.potential = g.k_p * w * w;
  out.phi = 4.0 * g.k_p * (R2 - r2) * (q - R2) / (d * d * d);
  out.phi_prime = 4.0 * g.k_p * (R2 - r2) * (3.0 * R2 - 2.0 * q - r2) / (d * d * d * d);
  return out;
}

/// U_ij(q); zero for q >= R^2; +infinity for q <= r^2 (outside the domain).
double CollisionPotential(const CollisionGains& gains, double q);
/// phi(q) = 2 dU/dq on (r^2, R^2), else 0. Paper: 4 k_p (R^2 - r^2)(q - R^2)/(q - r^2)^3;
/// smooth: -2 k_p (R^2 - q)^2 (q + 2R^2 - 3r^2) / ((R^2 - r^2)(q - r^2)^3).
double CollisionPhi(const CollisionGains& gains, double q);
/// phi'(q) on (r^2, R^2), else 0. Paper: 4 k_p (R^2 - r^2)(3R^2 - 2q - r^2)/(q - r^2)^4;
/// smooth: 12 k_p (R^2 - r^2)(R^2 - q) / (q - r^2)^4.
double CollisionPhiDerivative(const CollisionGains& gains, double q);

}  // namespace rt
