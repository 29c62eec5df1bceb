#pragma once
/// The robust adaptive region tracking controller of Fu, Lv and Yu (2023), paper eq. (3).
///
/// Symbols (paper -> code), all per robot i, evaluated at T_i = A (x_i - x_o):
///   Delta x_i                  dx         x_i - x_o
///   Delta xi_i                 dxi        region force, grad_T P_G^i
///   Delta rho_i                drho       collision force, sum_j phi(q_ij) (T_i - T_j)
///   Delta zeta_i               dzeta      alpha_i dxi + drho (region tracking index)
///   xdot_ri                    xdot_r     xdot_o - A^-1 Adot dx - A^-1 dzeta
///   xddot_ri                   xddot_r    its exact time derivative (uses neighbours' velocities)
///   s_i                        s          xdot_i - xdot_r (sliding variable)
///   Y_i                        Y          [xddot_r + g e_z, xdot_r]  (n x 2 regressor)
///   theta_hat_i                theta_hat  estimate of [M_i, eta_i]
///   beta_hat_i, delta_i        beta_hat, delta
///   v_i                        v_robust   -beta_hat^2 s / (beta_hat |s| + delta)
///   tau_i                      tau        -k_s s - A^T dzeta + Y theta_hat + v_robust
/// Adaptive laws: theta_hat' = -k_theta Y^T s, beta_hat' = k_beta |s|, delta' = -k_delta delta.
///
/// The step is split in three stages so that the simulation loop reads as its data flow:
///   ComputeTrackingTerms  -> everything up to s and Y at (t, x, xdot)
///   IntegrateAdaptiveLaws -> theta_hat, beta_hat, delta from step k to k+1
///   ComputeControlInput   -> tau with the step-(k+1) estimates
///
/// Discrete adaptive law, stable by design. The input is held over each step of length dt. With
/// the explicit order (tau_k from theta_hat_k, then update), the sampled loop of s and the
/// parameter error has determinant 1 - (k_s + eta) dt / M + k_theta |Y|^2 dt^2 / M (the true
/// damping eta adds to the sliding gain), so it grows as soon as k_theta |Y|^2 dt > k_s + eta:
/// exactly what happens when the quadratic potential makes Y large far from the region. Using
/// theta_hat_{k+1} = theta_hat_k - dt k_theta Y_k^T s_k in tau_k (semi-implicit, symplectic
/// Euler) cancels that term: the determinant becomes 1 - (k_s + eta) dt / M < 1 for every Y,
/// and the remaining condition is the much weaker
///   k_theta |Y|^2 dt^2 / M < 4 - 2 (k_s + eta) dt / M,
/// which the simulator monitors (it knows the true M) and reports as `adaptation_step_ratio`
/// (with the Frobenius norm of Y, which bounds its largest singular value: conservative).
/// docs/controller.md derives both orders.
/// delta is integrated exactly (delta_{k+1} = delta_k exp(-k_delta dt)).
///
/// Actuator limits (docs/saturation.md). The plant receives sat(tau) = tau min(1, F / |tau|)
/// with F = RobotGains::max_force (+inf: unlimited, sat(tau) = tau exactly). With
/// SaturationMode::kNone the law is the paper's and only the plant clips. With
/// kFreezeAdaptation (conditional integration) the adaptive step of theta_hat and beta_hat is
/// taken only when the input it produces is within the limit; otherwise both keep their
/// values (delta decays as always), so neither integrates an error the actuator cannot remove.
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/neighbors.h"
#include "core/obstacle_field.h"
#include "core/parallel.h"
#include "core/potentials.h"
#include "core/region.h"
#include "core/region_motion.h"
#include "core/types.h"

namespace rt {

enum class ControllerKind {
  kProposed,      ///< ln cosh region potential (the paper's controller)
  kConventional,  ///< quadratic region potential, otherwise the same law
};

/// "proposed" or "conventional".
std::string ControllerName(ControllerKind kind);
/// Parses a controller name; throws std::invalid_argument on anything else.
ControllerKind ParseControllerKind(const std::string& name);

/// What the controller does about its actuator limit.
enum class SaturationMode {
  kNone,              ///< the paper's law; the plant clips (adaptation may wind up)
  kFreezeAdaptation,  ///< no adaptive step of theta_hat, beta_hat when it would saturate
};

/// "none" or "freeze_adaptation".
std::string SaturationModeName(SaturationMode mode);
/// Parses a saturation mode name; throws std::invalid_argument on anything else.
SaturationMode ParseSaturationMode(const std::string& name);

/// sat(tau) = tau min(1, max_force / |tau|) (N); tau itself, bit for bit, when |tau| <= max_force.
/// A clipped input's norm is <= max_force in floating point too (not a few ulps above it).
Vec3 SaturateInput(const Vec3& tau, double max_force);
/// The same with |tau| already known (tau_norm = tau.norm()), bit for bit.
inline Vec3 SaturateInput(const Vec3& tau, double max_force, double tau_norm) {
  if (!(tau_norm > max_force)) return tau;
  double scale = max_force / tau_norm;
  Vec3 clipped = scale * tau;
  // the rounded product can land a few ulps above max_force: step the scale down an ulp at a time
  while (clipped.norm() > max_force) {
    scale = std::nextafter(scale, 0.0);
    clipped = scale * tau;
  }
  return clipped;
}

/// Gains and initial estimates of one robot's controller.
struct RobotGains {
  double k_g = 1.0;                  ///< region potential gain k_g > 0
  double alpha = 1.0;                ///< weight alpha_i > 0 of the region force
  double k_p = 1.0;                  ///< collision potential gain k_p > 0
  double R = 1.0;                    ///< sensing radius R > r, T units
  double r = 0.5;                    ///< safe distance r > 0, T units
  double k_s = 10.0;                 ///< sliding gain k_s > 0, N s/m
  double k_beta = 0.1;               ///< beta_hat adaptation gain > 0
  double k_delta = 0.5;              ///< delta decay rate > 0, 1/s
  double k_theta = 0.1;              ///< theta_hat adaptation gain > 0
  Vec2 theta_hat0 = Vec2(1.0, 1.0);  ///< initial [M_hat (kg), eta_hat (N s/m)]
  double beta_hat0 = 0.0;            ///< initial beta_hat >= 0, N
  double delta0 = 1.0;               ///< initial delta > 0, N
  double max_force = std::numeric_limits<double>::infinity();  ///< actuator limit |tau| > 0, N
};

/// Immutable controller model: region, its motion, per-robot gains.
struct ControllerModel {
  ControllerKind kind = ControllerKind::kProposed;
  int dim = 2;
  Region region;
  RegionMotion motion;
  std::vector<RobotGains> gains;  ///< one per robot
  double gravity = 0.0;           ///< m/s^2 along -z (3D only); enters the regressor
  CollisionPotentialKind collision_potential = CollisionPotentialKind::kPaper;
  RegionSmoothing region_smoothing = RegionSmoothing::kPaper;
  double region_smoothing_width = 0.1;  ///< w of the cubic blend, units of f (> 0)
  SaturationMode saturation = SaturationMode::kNone;
  /// Obstacles avoided through a world-space barrier in dzeta (docs/obstacles.md); when empty
  /// the law is exactly the paper's.
  ObstacleField obstacles;
};

/// Throws ValidationError (core/validation_error.h) naming the parameter (and robot) of the
/// first broken rule.
void ValidateControllerModel(const ControllerModel& model);

/// Per-step and adaptive state of the controller (one entry per robot).
struct ControllerData {
  // adaptive states, integrated by IntegrateAdaptiveLaws
  std::vector<Vec2> theta_hat;
  std::vector<double> beta_hat, delta;

  // tracking terms at the current step
  RegionFrame frame;
  std::vector<Vec3> dx, T, T_dot, dxi, drho, dzeta, dzeta_dot, xdot_r, xddot_r, s;
  std::vector<double> s_norm;  ///< |s_i| (m/s), shared by the adaptive laws, input and metrics
  std::vector<double> region_potential;     ///< alpha_i P_G^i
  std::vector<double> collision_potential;  ///< U_R^i
  std::vector<double> max_row;              ///< max_l f_l(T_i - c_l): <= 0 inside
  /// RegionWorldDistance(region, frame, x_i) (core/region_metrics.h), m: 0 inside; from the
  /// region force's own row evaluations, bit for bit
  std::vector<double> region_distance;
  NeighborList neighbors;

  // control input at the current step: commanded tau and applied sat(tau)
  std::vector<Vec3> v_robust, tau, tau_applied;
  std::vector<uint8_t> saturated;          ///< 1 if |tau_i| > max_force_i (tau_applied != tau)
  std::vector<uint8_t> adaptation_frozen;  ///< 1 if the last adaptive step was skipped

  // safety: smallest T-space distance among neighbour pairs (+inf when none within R)
  double min_sep_T = 0.0;
  int min_sep_pair[2] = {-1, -1};
  bool safety_violated = false;  ///< some pair at T-distance <= r (term skipped, run must stop)

  NeighborGrid grid;  // reused search storage

  // per-robot parts of the safety reduction (merged serially, in index order)
  std::vector<double> nearest_q;   ///< smallest q = |T_i - T_j|^2 over neighbours j > i
  std::vector<int> nearest_j;      ///< that neighbour, -1 if none
  std::vector<uint8_t> too_close;  ///< 1 if some neighbour is at T-distance <= r

  // obstacle terms (sized only when the model has obstacles): potential, clearance, safety
  ObstacleData obstacles;
};

/// Data sized for the model's robots with the initial estimates.
ControllerData MakeControllerData(const ControllerModel& model);

/// Stage 1: tracking terms at time t for positions x and velocities v (m, m/s).
/// Throws SingularTransformError if Abar(t) is singular. `parallel` may split the loops over
/// robots across threads; the result is bit-identical whatever the split.
void ComputeTrackingTerms(const ControllerModel& model, double t, std::span<const Vec3> x,
                          std::span<const Vec3> v, ControllerData& data,
                          const ParallelFor& parallel = SerialFor);
/// Stage 2: semi-implicit step of the adaptive laws over dt (s), from the stage-1 terms.
void IntegrateAdaptiveLaws(const ControllerModel& model, double dt, ControllerData& data,
                           const ParallelFor& parallel = SerialFor);
/// Stage 3: tau_i from the stage-1 terms and the current estimates.
void ComputeControlInput(const ControllerModel& model, ControllerData& data,
                         const ParallelFor& parallel = SerialFor);

/// Regressor Y_i = [xddot_r + g e_z, xdot_r] (n x 2) from the stage-1 terms.
inline Eigen::Matrix<double, 3, 2> Regressor(const ControllerModel& model,
                                             const ControllerData& data, int i) {
  Eigen::Matrix<double, 3, 2> Y;
  Y.col(0) = data.xddot_r[i];
  Y(2, 0) += model.gravity;
  Y.col(1) = data.xdot_r[i];
  return Y;
}

/// The Lyapunov function of docs/controller.md ("8. Lyapunov function") for known true
/// parameters (mass, damping, disturbance bound per robot): sum_i 1/2 M s^2 + alpha P_G
/// + 1/2 U_R + |theta_err|^2/(2 k_theta) + (beta_hat - beta)^2 / (2 k_beta) + delta / k_delta
/// (+ the obstacle potential sum_o U_io when the model has obstacles, docs/obstacles.md).
/// Uses the stage-1 terms.
double LyapunovFunction(const ControllerModel& model, const ControllerData& data,
                        std::span<const double> mass, std::span<const double> damping,
                        std::span<const double> beta);

}  // namespace rt
