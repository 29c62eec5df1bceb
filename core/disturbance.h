#pragma once
/// Bounded input disturbances tau_d_i(t), |tau_d_i(t)| <= beta_i for every t (by construction).
///
/// Every kind is a unit-bounded shape times the bound:
///   none        0
///   constant    bound * direction                         (direction given or random per robot)
///   step        bound * direction for t >= t_start        (pulse: and t < t_end)
///   sinusoid    bound / sqrt(dim) per axis * sum_k w_k sin(2 pi f_k t + phi_ik), sum_k w_k = 1
///               (frequencies given; phases random per robot and axis, or all zero)
///   random      band-limited noise: `components` random-phase sinusoids per axis with
///               frequencies drawn uniformly in [frequency_min, frequency_max] and random
///               weights, normalised as for `sinusoid`
/// Random draws come from DeriveSeed(seed, robot index): reproducible and per robot.
#include <cstdint>
#include <string>
#include <vector>

#include "core/types.h"

namespace rt {

enum class DisturbanceKind { kNone, kConstant, kStep, kSinusoid, kRandom };

std::string DisturbanceName(DisturbanceKind kind);
/// Throws std::invalid_argument for an unknown name.
DisturbanceKind ParseDisturbanceKind(const std::string& name);

/// Parameters shared by the robots' disturbances.
struct DisturbanceSpec {
  DisturbanceKind kind = DisturbanceKind::kNone;
  double bound = 0.0;                          ///< beta, N
  bool random_direction = true;                ///< constant/step: random unit direction per robot
  Vec3 direction = Vec3::UnitX();              ///< constant/step when not random, unit
  double t_start = 0.0;                        ///< step/pulse start, s
  double t_end = -1.0;                         ///< pulse end, s (< t_start: a step that stays on)
  std::vector<double> frequencies_hz = {0.5};  ///< sinusoid
  std::vector<double> weights;                 ///< sinusoid weights (empty: equal)
  bool random_phase = true;                    ///< sinusoid
  int components = 8;                          ///< random
  double frequency_min_hz = 0.1;               ///< random
  double frequency_max_hz = 2.0;               ///< random
};

/// Throws ValidationError (core/validation_error.h) naming the broken rule (a 2D scene's direction
/// must have a non-zero x or y: its z component is dropped).
void ValidateDisturbance(const DisturbanceSpec& spec, int dim = 3);

/// One robot's compiled disturbance.
class RobotDisturbance {
 public:
  RobotDisturbance() = default;
  RobotDisturbance(const DisturbanceSpec& spec, int dim, uint64_t seed);
  /// tau_d(t), N. |result| <= bound.
  Vec3 Eval(double t) const;
  double bound() const { return bound_; }

 private:
  DisturbanceKind kind_ = DisturbanceKind::kNone;
  int dim_ = 2;
  double bound_ = 0.0;
  Vec3 direction_ = Vec3::Zero();
  double t_start_ = 0.0, t_end_ = -1.0;
  struct Wave {
    double omega, weight;
    Vec3 phase;
  };
  std::vector<Wave> waves_;
};

/// The disturbances of n robots, seeded per robot from `seed`.
std::vector<RobotDisturbance> MakeDisturbances(const DisturbanceSpec& spec, int n, int dim,
                                               uint64_t seed);

}  // namespace rt
