#include "core/region.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/validation_error.h"

namespace rt {
namespace {

/// (sum_k |z_k|^p)^(1/p) over the first dim components, computed without overflow.
double PNorm(const Vec3& z, double p, int dim) {
  double largest = 0.0;
  for (int k = 0; k < dim; ++k) largest = std::max(largest, std::abs(z[k]));
  if (largest == 0.0) return 0.0;
  // plain 2-norm unless squaring would overflow or underflow (then the scaled sum below)
  if (p == 2.0 && largest > 1e-150 && largest < 1e150) return z.head(dim).norm();
  double sum = 0.0;
  for (int k = 0; k < dim; ++k) sum += std::pow(std::abs(z[k]) / largest, p);
  return largest * std::pow(sum, 1.0 / p);
}

/// Value, gradient and Hessian of rho(y) = |y / a|_p.
RowEval EvaluatePNorm(const Vec3& y, const Vec3& a, double p, int dim) {
  RowEval out;
  Vec3 z = Vec3::Zero();
  for (int k = 0; k < dim; ++k) z[k] = y[k] / a[k];
  const double rho = PNorm(z, p, dim);
  out.value = rho;
  if (rho == 0.0) return out;
  // g_k = d rho / d z_k = sign(z_k) |z_k / rho|^(p-1)
  // d2 rho / dz_k dz_m = (p-1)/rho [ |z_k / rho|^(p-2) delta_km - g_k g_m ]
  Vec3 g = Vec3::Zero();
  Vec3 diag = Vec3::Zero();
  for (int k = 0; k < dim; ++k) {
    const double w = std::abs(z[k]) / rho;
    const double w_pm2 = p == 2.0 ? 1.0 : std::pow(w, p - 2.0);
    diag[k] = w_pm2;
    g[k] = std::copysign(w_pm2 * w, z[k]);
  }
  Mat3 hz = Mat3::Zero();
  hz.diagonal() = diag;
  hz -= g * g.transpose();
  hz *= (p - 1.0) / rho;
  // chain rule through z = y / a
  for (int k = 0; k < dim; ++k) {
    out.gradient[k] = g[k] / a[k];
    for (int m = 0; m < dim; ++m) out.hessian(k, m) = hz(k, m) / (a[k] * a[m]);
  }
  return out;
}

}  // namespace

RowEval EvaluateRow(const RegionRow& row, const Vec3& T, int dim) {
  Vec3 y = T - row.centre;
  ProjectToDim(dim, y);
  RowEval out;
  switch (row.shape) {
    case RowShape::kSuperellipsoid: {
      out = EvaluatePNorm(y, row.semi_axes, row.exponent, dim);
      if (row.outside) {
        out.value = 1.0 - out.value;
        out.gradient = -out.gradient;
        out.hessian = -out.hessian;
      } else {
        out.value -= 1.0;
      }
      break;
    }
    case RowShape::kHalfSpace: {
      Vec3 n = row.normal;
      ProjectToDim(dim, n);
      out.value = n.dot(y) - row.offset;
      out.gradient = n;
      break;
    }
  }
  return out;
}

double RowValue(const RegionRow& row, const Vec3& T, int dim) {
  Vec3 y = T - row.centre;
  ProjectToDim(dim, y);
  switch (row.shape) {
    case RowShape::kSuperellipsoid: {
      Vec3 z = Vec3::Zero();
      for (int k = 0; k < dim; ++k) z[k] = y[k] / row.semi_axes[k];
      const double rho = PNorm(z, row.exponent, dim);
      return row.outside ? 1.0 - rho : rho - 1.0;
    }
    case RowShape::kHalfSpace: {
      Vec3 n = row.normal;
      ProjectToDim(dim, n);
      return n.dot(y) - row.offset;
    }
  }
  return 0.0;
}

double MaxRowValue(const Region& region, const Vec3& T) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const RegionRow& row : region.rows) worst = std::max(worst, RowValue(row, T, region.dim));
  return worst;
}

RegionRow MakeEllipsoid(const Vec3& centre, const Vec3& semi_axes) {
  return MakeSuperellipsoid(centre, semi_axes, 2.0);
}

RegionRow MakeSuperellipsoid(const Vec3& centre, const Vec3& semi_axes, double exponent) {
  RegionRow row;
  row.shape = RowShape::kSuperellipsoid;
  row.centre = centre;
  row.semi_axes = semi_axes;
  row.exponent = exponent;
  return row;
}

RegionRow MakeHalfSpace(const Vec3& centre, const Vec3& normal, double offset) {
  RegionRow row;
  row.shape = RowShape::kHalfSpace;
  row.centre = centre;
  const double length = normal.norm();
  row.normal = length > 0.0 ? Vec3(normal / length) : normal;
  row.offset = offset;
  return row;
}

std::vector<RegionRow> MakeAnnulus(const Vec3& centre, const Vec3& inner_semi_axes,
                                   const Vec3& outer_semi_axes) {
  RegionRow outer = MakeEllipsoid(centre, outer_semi_axes);
  RegionRow inner = MakeEllipsoid(centre, inner_semi_axes);
  inner.outside = true;
  return {outer, inner};
}

void ValidateRegion(const Region& region) {
  if (region.dim != 2 && region.dim != 3)
    throw ValidationError(ValidationSubject::kRegion, "dim", "region: dim must be 2 or 3");
  if (region.rows.empty())
    throw ValidationError(ValidationSubject::kRegion, "rows", "region: needs at least one row");
  for (size_t l = 0; l < region.rows.size(); ++l) {
    const RegionRow& row = region.rows[l];
    const std::string where = "region row " + std::to_string(l) + ": ";
    const int row_index = static_cast<int>(l);
    if (!row.centre.allFinite())
      throw ValidationError(ValidationSubject::kRegion, "centre", where + "centre must be finite",
                            row_index);
    if (row.shape == RowShape::kSuperellipsoid) {
      for (int k = 0; k < region.dim; ++k)
        if (!(row.semi_axes[k] > 0.0) || !std::isfinite(row.semi_axes[k]))
          throw ValidationError(ValidationSubject::kRegion, "semi_axes",
                                where + "semi-axes must be positive and finite", row_index);
      if (!(row.exponent >= 2.0) || !std::isfinite(row.exponent))
        throw ValidationError(ValidationSubject::kRegion, "exponent",
                              where + "exponent must be >= 2 (C2 and bounded gradient)", row_index);
    } else {
      Vec3 n = row.normal;
      ProjectToDim(region.dim, n);
      if (!(std::abs(n.norm() - 1.0) < 1e-9))
        throw ValidationError(ValidationSubject::kRegion, "normal",
                              where + "normal must be a non-zero vector in the scene's plane",
                              row_index);
      if (!std::isfinite(row.offset))
        throw ValidationError(ValidationSubject::kRegion, "offset", where + "offset must be finite",
                              row_index);
    }
  }
}

}  // namespace rt
