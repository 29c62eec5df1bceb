#include "core/potentials.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/region_metrics.h"

namespace rt {

double LogCosh(double x) {
  const double a = std::abs(x);
  // ln cosh a = a + ln(1 + e^{-2a}) - ln 2
  return a + std::log1p(std::exp(-2.0 * a)) - std::log(2.0);
}

RegionPotentialEval EvaluateRegionPotential(const Region& region, RegionPotentialKind kind,
                                            double k_g, const Vec3& T) {
  return EvaluateRegionPotential(region, kind, k_g, T, RegionSmoothing::kPaper, 0.1);
}

std::string RegionSmoothingName(RegionSmoothing smoothing) {
  return smoothing == RegionSmoothing::kPaper ? "paper" : "cubic_blend";
}

RegionSmoothing ParseRegionSmoothing(const std::string& name) {
  if (name == "paper") return RegionSmoothing::kPaper;
  if (name == "cubic_blend") return RegionSmoothing::kCubicBlend;
  throw std::invalid_argument("region_smoothing must be 'paper' or 'cubic_blend', not '" + name +
                              "'");
}

SmoothRamp EvaluateSmoothRamp(double f, double width) {
  SmoothRamp h;
  if (!(f > 0.0)) return h;
  if (f >= width) {
    h.value = f - width / 3.0;
    h.slope = 1.0;
    return h;
  }
  // u = f / w: h = w (u^2 - u^3 / 3), h' = 2u - u^2, h'' = 2 (1 - u) / w
  const double u = f / width;
  h.value = width * u * u * (1.0 - u / 3.0);
  h.slope = u * (2.0 - u);
  h.curvature = 2.0 * (1.0 - u) / width;
  return h;
}

RegionPotentialEval EvaluateRegionPotential(const Region& region, RegionPotentialKind kind,
                                            double k_g, const Vec3& T, RegionSmoothing smoothing,
                                            double width, const Mat3* distance_A) {
  RegionPotentialEval out;
  out.max_row = -std::numeric_limits<double>::infinity();
  RowEval f;
  for (const RegionRow& row : region.rows) {
    // one evaluation of the row: its value, and its derivatives only when it is violated
    const bool violated = EvaluateRowIfViolated(row, T, region.dim, f);
    out.max_row = std::max(out.max_row, f.value);
    if (!violated) continue;  // only violated rows contribute
    if (distance_A)
      out.world_distance = std::max(out.world_distance, RowWorldDistance(*distance_A, f));
    if (smoothing == RegionSmoothing::kPaper) {
      if (kind == RegionPotentialKind::kLnCosh) {
        const double th = std::tanh(f.value);
        const double sech2 = 1.0 - th * th;
        out.potential += k_g * LogCosh(f.value);
        out.force += k_g * th * f.gradient;
        out.hessian += k_g * (sech2 * f.gradient * f.gradient.transpose() + th * f.hessian);
      } else {
        out.potential += 0.5 * k_g * f.value * f.value;
        out.force += k_g * f.value * f.gradient;
        out.hessian += k_g * (f.gradient * f.gradient.transpose() + f.value * f.hessian);
      }
      continue;
    }
    const SmoothRamp h = EvaluateSmoothRamp(f.value, width);
    // G(h), G'(h), G''(h)
    double G = 0.0, dG = 0.0, ddG = 0.0;
    if (kind == RegionPotentialKind::kLnCosh) {
      G = LogCosh(h.value);
      dG = std::tanh(h.value);
      ddG = 1.0 - dG * dG;
    } else {
      G = 0.5 * h.value * h.value;
      dG = h.value;
      ddG = 1.0;
    }
    // grad = G' h' grad f; Hess = (G'' h'^2 + G' h'') grad f grad f^T + G' h' Hess f
    out.potential += k_g * G;
    out.force += (k_g * dG * h.slope) * f.gradient;
    out.hessian +=
        k_g * ((ddG * h.slope * h.slope + dG * h.curvature) * f.gradient * f.gradient.transpose() +
               (dG * h.slope) * f.hessian);
  }
  return out;
}

std::string CollisionPotentialName(CollisionPotentialKind kind) {
  return kind == CollisionPotentialKind::kPaper ? "paper" : "smooth";
}

CollisionPotentialKind ParseCollisionPotential(const std::string& name) {
  if (name == "paper") return CollisionPotentialKind::kPaper;
  if (name == "smooth") return CollisionPotentialKind::kSmooth;
  throw std::invalid_argument("collision_potential must be 'paper' or 'smooth', not '" + name +
                              "'");
}

double CollisionPotential(const CollisionGains& g, double q) {
  if (q >= g.R * g.R) return 0.0;
  if (q <= g.r * g.r) return std::numeric_limits<double>::infinity();
  return EvaluateCollisionTerms(g, q).potential;
}

double CollisionPhi(const CollisionGains& g, double q) {
  if (q >= g.R * g.R || q <= g.r * g.r) return 0.0;
  return EvaluateCollisionTerms(g, q).phi;
}

double CollisionPhiDerivative(const CollisionGains& g, double q) {
  if (q >= g.R * g.R || q <= g.r * g.r) return 0.0;
  return EvaluateCollisionTerms(g, q).phi_prime;
}

}  // namespace rt
