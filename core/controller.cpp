#include "core/controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "core/validation_error.h"

namespace rt {

std::string ControllerName(ControllerKind kind) {
  return kind == ControllerKind::kProposed ? "proposed" : "conventional";
}

ControllerKind ParseControllerKind(const std::string& name) {
  if (name == "proposed") return ControllerKind::kProposed;
  if (name == "conventional") return ControllerKind::kConventional;
  throw std::invalid_argument("controller must be 'proposed' or 'conventional', not '" + name +
                              "'");
}

std::string SaturationModeName(SaturationMode mode) {
  return mode == SaturationMode::kNone ? "none" : "freeze_adaptation";
}

SaturationMode ParseSaturationMode(const std::string& name) {
  if (name == "none") return SaturationMode::kNone;
  if (name == "freeze_adaptation") return SaturationMode::kFreezeAdaptation;
  throw std::invalid_argument("saturation must be 'none' or 'freeze_adaptation', not '" + name +
                              "'");
}

Vec3 SaturateInput(const Vec3& tau, double max_force) {
  return SaturateInput(tau, max_force, tau.norm());
}

void ValidateControllerModel(const ControllerModel& model) {
  if (model.dim != 2 && model.dim != 3)
    throw ValidationError(ValidationSubject::kController, "dim", "dim must be 2 or 3");
  if (model.region.dim != model.dim)
    throw ValidationError(ValidationSubject::kController, "dim", "region dim must equal dim");
  if (model.motion.dim != model.dim)
    throw ValidationError(ValidationSubject::kController, "dim", "motion dim must equal dim");
  ValidateRegion(model.region);
  ValidateMotion(model.motion);
  if (!std::isfinite(model.gravity) || model.gravity < 0.0)
    throw ValidationError(ValidationSubject::kController, "gravity",
                          "gravity must be finite and >= 0");
  if (model.dim == 2 && model.gravity != 0.0)
    throw ValidationError(ValidationSubject::kController, "gravity",
                          "gravity must be 0 in 2D scenes");
  if (!(model.region_smoothing_width > 0.0) || !std::isfinite(model.region_smoothing_width))
    throw ValidationError(ValidationSubject::kController, "region_smoothing_width",
                          "region_smoothing_width must be positive and finite");
  for (size_t i = 0; i < model.gains.size(); ++i) {
    const RobotGains& g = model.gains[i];
    const std::string robot = " (robot " + std::to_string(i) + ")";
    auto positive = [&](double value, const char* name) {
      if (!(value > 0.0) || !std::isfinite(value))
        throw ValidationError(ValidationSubject::kController, name,
                              std::string(name) + " must be positive and finite" + robot,
                              static_cast<int>(i));
    };
    positive(g.k_g, "k_g");
    positive(g.alpha, "alpha");
    positive(g.k_p, "k_p");
    positive(g.r, "r");
    positive(g.R, "R");
    positive(g.k_s, "k_s");
    positive(g.k_beta, "k_beta");
    positive(g.k_delta, "k_delta");
    positive(g.k_theta, "k_theta");
    positive(g.delta0, "delta0");
    if (!(g.r < g.R))
      throw ValidationError(ValidationSubject::kController, "r", "r must be smaller than R" + robot,
                            static_cast<int>(i));
    if (!(g.beta_hat0 >= 0.0) || !std::isfinite(g.beta_hat0))
      throw ValidationError(ValidationSubject::kController, "beta_hat0",
                            "beta_hat0 must be >= 0 and finite" + robot, static_cast<int>(i));
    if (!g.theta_hat0.allFinite())
      throw ValidationError(ValidationSubject::kController, "theta_hat0",
                            "theta_hat0 must be finite" + robot, static_cast<int>(i));
    if (!(g.max_force > 0.0))  // +inf (unlimited) is allowed
      throw ValidationError(ValidationSubject::kController, "max_force",
                            "max_force must be positive" + robot, static_cast<int>(i));
  }
  if (!model.obstacles.empty())
    ValidateObstacleField(model.obstacles, model.dim, static_cast<int>(model.gains.size()));
}

ControllerData MakeControllerData(const ControllerModel& model) {
  const size_t n = model.gains.size();
  ControllerData data;
  data.theta_hat.resize(n);
  data.beta_hat.resize(n);
  data.delta.resize(n);
  for (size_t i = 0; i < n; ++i) {
    data.theta_hat[i] = model.gains[i].theta_hat0;
    data.beta_hat[i] = model.gains[i].beta_hat0;
    data.delta[i] = model.gains[i].delta0;
  }
  for (auto* v :
       {&data.dx, &data.T, &data.T_dot, &data.dxi, &data.drho, &data.dzeta, &data.dzeta_dot,
        &data.xdot_r, &data.xddot_r, &data.s, &data.v_robust, &data.tau, &data.tau_applied})
    v->assign(n, Vec3::Zero());
  data.s_norm.assign(n, 0.0);
  data.saturated.assign(n, 0);
  data.adaptation_frozen.assign(n, 0);
  data.region_potential.assign(n, 0.0);
  data.collision_potential.assign(n, 0.0);
  data.max_row.assign(n, 0.0);
  data.region_distance.assign(n, 0.0);
  data.nearest_q.assign(n, 0.0);
  data.nearest_j.assign(n, -1);
  data.too_close.assign(n, 0);
  if (!model.obstacles.empty()) data.obstacles.Resize(static_cast<int>(n));
  return data;
}

namespace {

/// Obstacle barrier of robot i added to its tracking index and rate (docs/obstacles.md):
/// dzeta += Abar^T grad_x U, dzeta_dot += Abardot^T grad_x U + Abar^T d/dt grad_x U.
void AddObstacleTerms(const ControllerModel& model, const RegionFrame& fr, int i, const Vec3& x,
                      const Vec3& v, ControllerData& data, Vec3& dzeta, Vec3& dzeta_dot) {
  const ObstacleRobotTerms o =
      EvaluateObstacleTerms(model.obstacles, data.obstacles.broadphase, i, x, v);
  data.obstacles.potential[i] = o.potential;
  data.obstacles.clearance[i] = o.min_clearance;
  data.obstacles.nearest[i] = o.nearest;
  data.obstacles.too_close[i] = o.too_close ? 1 : 0;
  dzeta += fr.A_bar.transpose() * o.force;
  dzeta_dot += fr.A_bar_dot.transpose() * o.force + fr.A_bar.transpose() * o.force_rate;
}

}  // namespace

void ComputeTrackingTerms(const ControllerModel& model, double t, std::span<const Vec3> x,
                          std::span<const Vec3> v, ControllerData& data,
                          const ParallelFor& parallel) {
  const int n = static_cast<int>(model.gains.size());
  const int dim = model.dim;
  // a programming error, not bad input: abort loudly rather than read out of bounds
  if (x.size() != static_cast<size_t>(n) || v.size() != static_cast<size_t>(n)) {
    std::fprintf(stderr, "ComputeTrackingTerms: %zu positions and %zu velocities for %d robots\n",
                 x.size(), v.size(), n);
    std::abort();
  }
  const RegionPotentialKind potential_kind = model.kind == ControllerKind::kProposed
                                                 ? RegionPotentialKind::kLnCosh
                                                 : RegionPotentialKind::kQuadratic;

  // region motion and the matrices of the reference velocity
  data.frame = EvaluateMotion(model.motion, t);
  const RegionFrame& fr = data.frame;
  const Mat3& A_inv = fr.A_bar;                   // A^-1
  const Mat3 B = A_inv * fr.A_dot;                // A^-1 Adot
  const Mat3 B_dot = -B * B + A_inv * fr.A_ddot;  // d/dt (A^-1 Adot)
  const Mat3 C = B * A_inv;                       // A^-1 Adot A^-1 = -d(A^-1)/dt

  // normalised coordinates and their rates
  parallel(n, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      data.dx[i] = x[i] - fr.origin;
      data.T[i] = fr.A * data.dx[i];
      data.T_dot[i] = fr.A_dot * data.dx[i] + fr.A * (v[i] - fr.origin_dot);
    }
  });

  // neighbours within the largest sensing radius
  double max_R = 0.0;
  for (const RobotGains& g : model.gains) max_R = std::max(max_R, g.R);
  data.grid.Find(data.T, max_R, dim, data.neighbors, parallel);

  // obstacles placed at t, in a broadphase grid (docs/obstacles.md)
  const bool has_obstacles = !model.obstacles.empty();
  if (has_obstacles) data.obstacles.broadphase.Build(model.obstacles, t, dim);

  parallel(n, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const RobotGains& g = model.gains[i];

      // region force dxi and its rate H_P Tdot
      const RegionPotentialEval region =
          EvaluateRegionPotential(model.region, potential_kind, g.k_g, data.T[i],
                                  model.region_smoothing, model.region_smoothing_width, &fr.A);
      data.dxi[i] = region.force;
      data.max_row[i] = region.max_row;
      data.region_distance[i] = region.world_distance;
      data.region_potential[i] = g.alpha * region.potential;

      // collision force drho and its rate
      const CollisionGains cg{g.k_p, g.R, g.r, model.collision_potential};
      const double R2 = g.R * g.R, r2 = g.r * g.r;
      Vec3 drho = Vec3::Zero(), drho_dot = Vec3::Zero();
      double collision = 0.0;
      double nearest_q = std::numeric_limits<double>::infinity();
      int nearest_j = -1;
      uint8_t too_close = 0;
      for (const int j : data.neighbors.Of(i)) {
        const Vec3 u = data.T[i] - data.T[j];
        const double q = u.squaredNorm();
        if (j > i && q < nearest_q) {
          nearest_q = q;
          nearest_j = j;
        }
        if (q >= R2) continue;
        if (q <= r2) {  // outside the potential's domain: a safety violation, never integrated
          too_close = 1;
          continue;
        }
        const CollisionTerms c = EvaluateCollisionTerms(cg, q);
        const Vec3 du = data.T_dot[i] - data.T_dot[j];
        drho += c.phi * u;
        drho_dot += c.phi * du + (2.0 * c.phi_prime * u.dot(du)) * u;  // Hess_u U (Tdot_i - Tdot_j)
        collision += c.potential;
      }
      data.drho[i] = drho;
      data.collision_potential[i] = collision;
      data.nearest_q[i] = nearest_q;
      data.nearest_j[i] = nearest_j;
      data.too_close[i] = too_close;

      // tracking index, reference velocity and acceleration, sliding variable
      Vec3 dzeta = g.alpha * region.force + drho;
      Vec3 dzeta_dot = g.alpha * (region.hessian * data.T_dot[i]) + drho_dot;
      if (has_obstacles) AddObstacleTerms(model, fr, i, x[i], v[i], data, dzeta, dzeta_dot);
      const Vec3 rel_v = v[i] - fr.origin_dot;
      data.dzeta[i] = dzeta;
      data.dzeta_dot[i] = dzeta_dot;
      data.xdot_r[i] = fr.origin_dot - B * data.dx[i] - A_inv * dzeta;
      data.xddot_r[i] =
          fr.origin_ddot - B_dot * data.dx[i] - B * rel_v + C * dzeta - A_inv * dzeta_dot;
      data.s[i] = v[i] - data.xdot_r[i];
      data.s_norm[i] = data.s[i].norm();
    }
  });

  // safety reduction, serially in index order (deterministic whatever the split)
  data.min_sep_T = std::numeric_limits<double>::infinity();
  data.min_sep_pair[0] = data.min_sep_pair[1] = -1;
  data.safety_violated = false;
  double min_q = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    data.safety_violated = data.safety_violated || data.too_close[i];
    if (data.nearest_q[i] < min_q) {
      min_q = data.nearest_q[i];
      data.min_sep_pair[0] = i;
      data.min_sep_pair[1] = data.nearest_j[i];
    }
  }
  data.min_sep_T = std::sqrt(min_q);
  if (has_obstacles) data.obstacles.Reduce();
}

namespace {

/// tau_i = -k_s s - A^T dzeta + Y theta_hat + v_robust for the given estimates; the robust
/// term is written to `v_robust`.
Vec3 ControlLaw(const RobotGains& g, const Mat3& A_T, const Vec3& s, double s_norm,
                const Vec3& dzeta, const Eigen::Matrix<double, 3, 2>& Y, const Vec2& theta_hat,
                double beta_hat, double delta, Vec3& v_robust) {
  const double denominator = beta_hat * s_norm + delta;
  v_robust = denominator > 0.0 ? Vec3(-(beta_hat * beta_hat / denominator) * s) : Vec3::Zero();
  return -g.k_s * s - A_T * dzeta + Y * theta_hat + v_robust;
}

}  // namespace

void IntegrateAdaptiveLaws(const ControllerModel& model, double dt, ControllerData& data,
                           const ParallelFor& parallel) {
  const int n = static_cast<int>(model.gains.size());
  const bool freeze = model.saturation == SaturationMode::kFreezeAdaptation;
  const Mat3 A_T = data.frame.A.transpose();
  parallel(n, [&](int begin, int end) {
    // exp(-k_delta dt) once per distinct k_delta (the robots usually share one)
    double decay_exponent = std::numeric_limits<double>::quiet_NaN(), decay = 1.0;
    for (int i = begin; i < end; ++i) {
      const RobotGains& g = model.gains[i];
      const Eigen::Matrix<double, 3, 2> Y = Regressor(model, data, i);
      const double exponent = -g.k_delta * dt;
      if (!(exponent == decay_exponent)) {
        decay_exponent = exponent;
        decay = std::exp(exponent);
      }
      data.delta[i] *= decay;
      const Vec2 theta_next = data.theta_hat[i] - dt * g.k_theta * (Y.transpose() * data.s[i]);
      const double beta_next = data.beta_hat[i] + dt * g.k_beta * data.s_norm[i];
      if (freeze) {
        // conditional integration: skip the step if the input it yields exceeds the limit
        Vec3 v_robust;
        const Vec3 tau = ControlLaw(g, A_T, data.s[i], data.s_norm[i], data.dzeta[i], Y, theta_next,
                                    beta_next, data.delta[i], v_robust);
        data.adaptation_frozen[i] = tau.norm() > g.max_force ? 1 : 0;
        if (data.adaptation_frozen[i]) continue;
      }
      data.theta_hat[i] = theta_next;
      data.beta_hat[i] = beta_next;
    }
  });
}

void ComputeControlInput(const ControllerModel& model, ControllerData& data,
                         const ParallelFor& parallel) {
  const int n = static_cast<int>(model.gains.size());
  const Mat3 A_T = data.frame.A.transpose();
  parallel(n, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const RobotGains& g = model.gains[i];
      data.tau[i] =
          ControlLaw(g, A_T, data.s[i], data.s_norm[i], data.dzeta[i], Regressor(model, data, i),
                     data.theta_hat[i], data.beta_hat[i], data.delta[i], data.v_robust[i]);
      const double tau_norm = data.tau[i].norm();
      data.tau_applied[i] = SaturateInput(data.tau[i], g.max_force, tau_norm);
      data.saturated[i] = tau_norm > g.max_force ? 1 : 0;
    }
  });
}

double LyapunovFunction(const ControllerModel& model, const ControllerData& data,
                        std::span<const double> mass, std::span<const double> damping,
                        std::span<const double> beta) {
  double V = 0.0;
  const int n = static_cast<int>(model.gains.size());
  for (int i = 0; i < n; ++i) {
    const RobotGains& g = model.gains[i];
    const Vec2 theta_error = data.theta_hat[i] - Vec2(mass[i], damping[i]);
    const double beta_error = data.beta_hat[i] - beta[i];
    V += 0.5 * mass[i] * data.s[i].squaredNorm() + data.region_potential[i] +
         0.5 * data.collision_potential[i] + theta_error.squaredNorm() / (2.0 * g.k_theta) +
         beta_error * beta_error / (2.0 * g.k_beta) + data.delta[i] / g.k_delta;
    if (!model.obstacles.empty()) V += data.obstacles.potential[i];
  }
  return V;
}

}  // namespace rt
