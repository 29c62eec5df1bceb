#include "core/disturbance.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/random.h"
#include "core/validation_error.h"

namespace rt {

std::string DisturbanceName(DisturbanceKind kind) {
  switch (kind) {
    case DisturbanceKind::kNone:
      return "none";
    case DisturbanceKind::kConstant:
      return "constant";
    case DisturbanceKind::kStep:
      return "step";
    case DisturbanceKind::kSinusoid:
      return "sinusoid";
    case DisturbanceKind::kRandom:
      return "random";
  }
  return "none";
}

DisturbanceKind ParseDisturbanceKind(const std::string& name) {
  for (DisturbanceKind k :
       {DisturbanceKind::kNone, DisturbanceKind::kConstant, DisturbanceKind::kStep,
        DisturbanceKind::kSinusoid, DisturbanceKind::kRandom})
    if (DisturbanceName(k) == name) return k;
  throw std::invalid_argument(
      "disturbance type must be one of none, constant, step, sinusoid, "
      "random; not '" +
      name + "'");
}

void ValidateDisturbance(const DisturbanceSpec& spec, int dim) {
  if (!(spec.bound >= 0.0) || !std::isfinite(spec.bound))
    throw ValidationError(ValidationSubject::kDisturbance, "bound",
                          "bound must be >= 0 and finite");
  if (spec.kind == DisturbanceKind::kConstant || spec.kind == DisturbanceKind::kStep) {
    Vec3 direction = spec.direction;
    ProjectToDim(dim, direction);
    if (!spec.random_direction && !(direction.norm() > 0.0))
      throw ValidationError(ValidationSubject::kDisturbance, "direction",
                            dim == 2 ? "direction must have a non-zero x or y component"
                                     : "direction must be a non-zero vector");
  }
  if (spec.kind == DisturbanceKind::kSinusoid) {
    if (spec.frequencies_hz.empty())
      throw ValidationError(ValidationSubject::kDisturbance, "frequencies_hz",
                            "frequencies must list at least one frequency");
    for (double f : spec.frequencies_hz)
      if (!(f >= 0.0) || !std::isfinite(f))
        throw ValidationError(ValidationSubject::kDisturbance, "frequencies_hz",
                              "frequencies must be >= 0 and finite");
    if (!spec.weights.empty()) {
      if (spec.weights.size() != spec.frequencies_hz.size())
        throw ValidationError(ValidationSubject::kDisturbance, "weights",
                              "weights must have one entry per frequency");
      double sum = 0.0;
      for (double w : spec.weights) {
        if (!(w >= 0.0) || !std::isfinite(w))
          throw ValidationError(ValidationSubject::kDisturbance, "weights", "weights must be >= 0");
        sum += w;
      }
      if (!(sum > 0.0))
        throw ValidationError(ValidationSubject::kDisturbance, "weights",
                              "weights must not all be zero");
    }
  }
  if (spec.kind == DisturbanceKind::kRandom) {
    if (spec.components < 1)
      throw ValidationError(ValidationSubject::kDisturbance, "components",
                            "components must be >= 1");
    if (!(spec.frequency_min_hz >= 0.0) || !(spec.frequency_max_hz >= spec.frequency_min_hz) ||
        !std::isfinite(spec.frequency_max_hz))
      throw ValidationError(ValidationSubject::kDisturbance, "frequency_min_hz",
                            "need 0 <= frequency_min <= frequency_max, finite");
  }
}

RobotDisturbance::RobotDisturbance(const DisturbanceSpec& spec, int dim, uint64_t seed)
    : kind_(spec.kind), dim_(dim), bound_(spec.bound), t_start_(spec.t_start), t_end_(spec.t_end) {
  SplitMix64 rng(seed);
  const double two_pi = 2.0 * std::numbers::pi;
  switch (kind_) {
    case DisturbanceKind::kNone:
      break;
    case DisturbanceKind::kConstant:
    case DisturbanceKind::kStep: {
      if (spec.random_direction) {
        // uniform on the circle / sphere
        Vec3 d = Vec3::Zero();
        do {
          for (int k = 0; k < dim; ++k) d[k] = rng.Normal();
        } while (!(d.norm() > 1e-12));
        direction_ = d.normalized();
      } else {
        direction_ = spec.direction;
        ProjectToDim(dim, direction_);
        direction_.normalize();
      }
      break;
    }
    case DisturbanceKind::kSinusoid: {
      double total = 0.0;
      for (size_t k = 0; k < spec.frequencies_hz.size(); ++k)
        total += spec.weights.empty() ? 1.0 : spec.weights[k];
      for (size_t k = 0; k < spec.frequencies_hz.size(); ++k) {
        Wave w{two_pi * spec.frequencies_hz[k],
               (spec.weights.empty() ? 1.0 : spec.weights[k]) / total, Vec3::Zero()};
        if (spec.random_phase)
          for (int a = 0; a < 3; ++a) w.phase[a] = two_pi * rng.Uniform();
        waves_.push_back(w);
      }
      break;
    }
    case DisturbanceKind::kRandom: {
      std::vector<double> weight(spec.components);
      double total = 0.0;
      for (double& w : weight) total += (w = 0.1 + rng.Uniform());
      for (int k = 0; k < spec.components; ++k) {
        Wave w{two_pi * rng.Uniform(spec.frequency_min_hz, spec.frequency_max_hz),
               weight[k] / total, Vec3::Zero()};
        for (int a = 0; a < 3; ++a) w.phase[a] = two_pi * rng.Uniform();
        waves_.push_back(w);
      }
      break;
    }
  }
}

Vec3 RobotDisturbance::Eval(double t) const {
  switch (kind_) {
    case DisturbanceKind::kNone:
      return Vec3::Zero();
    case DisturbanceKind::kConstant:
      return bound_ * direction_;
    case DisturbanceKind::kStep: {
      const bool on = t >= t_start_ && (t_end_ < t_start_ || t < t_end_);
      return on ? Vec3(bound_ * direction_) : Vec3::Zero();
    }
    case DisturbanceKind::kSinusoid:
    case DisturbanceKind::kRandom: {
      // each axis is bounded by bound / sqrt(dim), so the norm is bounded by bound
      const double axis_bound = bound_ / std::sqrt(static_cast<double>(dim_));
      Vec3 out = Vec3::Zero();
      for (const Wave& w : waves_)
        for (int a = 0; a < dim_; ++a) out[a] += w.weight * std::sin(w.omega * t + w.phase[a]);
      return axis_bound * out;
    }
  }
  return Vec3::Zero();
}

std::vector<RobotDisturbance> MakeDisturbances(const DisturbanceSpec& spec, int n, int dim,
                                               uint64_t seed) {
  std::vector<RobotDisturbance> out;
  out.reserve(n);
  for (int i = 0; i < n; ++i)
    out.emplace_back(spec, dim, DeriveSeed(seed, static_cast<uint64_t>(i)));
  return out;
}

}  // namespace rt
