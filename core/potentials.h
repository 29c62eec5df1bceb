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
};

RegionPotentialEval EvaluateRegionPotential(const Region& region, RegionPotentialKind kind,
                                            double k_g, const Vec3& T);

/// ln cosh(x), accurate for large |x| (no overflow).
double LogCosh(double x);

/// Gains of the collision potential (T-space radii).
struct CollisionGains {
  double k_p = 1.0;  ///< k_p > 0
  double R = 1.0;    ///< sensing radius R > r
  double r = 0.5;    ///< safe distance r > 0
};

/// U_ij(q); zero for q >= R^2; +infinity for q <= r^2 (outside the domain).
double CollisionPotential(const CollisionGains& gains, double q);
/// phi(q) = 4 k_p (R^2 - r^2)(q - R^2)/(q - r^2)^3 on (r^2, R^2), else 0.
double CollisionPhi(const CollisionGains& gains, double q);
/// phi'(q) = 4 k_p (R^2 - r^2)(3R^2 - 2q - r^2)/(q - r^2)^4 on (r^2, R^2), else 0.
double CollisionPhiDerivative(const CollisionGains& gains, double q);

}  // namespace rt
