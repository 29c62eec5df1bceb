#include "core/potentials.h"

#include <cmath>
#include <limits>

namespace rt {

double LogCosh(double x) {
  const double a = std::abs(x);
  // ln cosh a = a + ln(1 + e^{-2a}) - ln 2
  return a + std::log1p(std::exp(-2.0 * a)) - std::log(2.0);
}

RegionPotentialEval EvaluateRegionPotential(const Region& region, RegionPotentialKind kind,
                                            double k_g, const Vec3& T) {
  RegionPotentialEval out;
  out.max_row = -std::numeric_limits<double>::infinity();
  for (const RegionRow& row : region.rows) {
    const double value = RowValue(row, T, region.dim);
    out.max_row = std::max(out.max_row, value);
    if (!(value > 0.0)) continue;  // only violated rows contribute
    const RowEval f = EvaluateRow(row, T, region.dim);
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
  }
  return out;
}

double CollisionPotential(const CollisionGains& g, double q) {
  const double R2 = g.R * g.R, r2 = g.r * g.r;
  if (q >= R2) return 0.0;
  if (q <= r2) return std::numeric_limits<double>::infinity();
  const double w = (q - R2) / (q - r2);
  return g.k_p * w * w;
}

double CollisionPhi(const CollisionGains& g, double q) {
  const double R2 = g.R * g.R, r2 = g.r * g.r;
  if (q >= R2 || q <= r2) return 0.0;
  const double d = q - r2;
  return 4.0 * g.k_p * (R2 - r2) * (q - R2) / (d * d * d);
}

double CollisionPhiDerivative(const CollisionGains& g, double q) {
  const double R2 = g.R * g.R, r2 = g.r * g.r;
  if (q >= R2 || q <= r2) return 0.0;
  const double d = q - r2;
  return 4.0 * g.k_p * (R2 - r2) * (3.0 * R2 - 2.0 * q - r2) / (d * d * d * d);
}

}  // namespace rt
