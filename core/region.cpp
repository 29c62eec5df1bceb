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
  // plain 2-norm unless squaring would overflow or underflow (then the scaled sum below); the
  // sum in Eigen's order for an aligned z.head(dim).norm() (z0^2 + z1^2, then + z2^2), which the
  // previous code used
  if (p == 2.0 && largest > 1e-150 && largest < 1e150) {
    double sum = z[0] * z[0] + z[1] * z[1];
    if (dim == 3) sum += z[2] * z[2];
    return std::sqrt(sum);
  }
  double sum = 0.0;
  for (int k = 0; k < dim; ++k) sum += std::pow(std::abs(z[k]) / largest, p);
  return largest * std::pow(sum, 1.0 / p);
}

/// A superellipsoid row's scaled offset z = (T - c) / a and rho = |z|_p: what its value and its
/// derivatives share.
struct PNormParts {
  Vec3 z = Vec3::Zero();
  double rho = 0.0;
};

PNormParts ScaledNorm(const RegionRow& row, const Vec3& T, int dim) {
  PNormParts out;
  for (int k = 0; k < dim; ++k) out.z[k] = (T[k] - row.centre[k]) / row.semi_axes[k];
  out.rho = PNorm(out.z, row.exponent, dim);
  return out;
}

/// Gradient and Hessian of rho(y) = |y / a|_p from z = y / a and rho (zero when rho = 0).
void PNormDerivatives(const PNormParts& parts, const Vec3& a, double p, int dim, RowEval& out) {
  out.gradient.setZero();
  out.hessian.setZero();
  const double rho = parts.rho;
  if (rho == 0.0) return;
  // g_k = d rho / d z_k = sign(z_k) |z_k / rho|^(p-1)
  // d2 rho / dz_k dz_m = (p-1)/rho [ |z_k / rho|^(p-2) delta_km - g_k g_m ]
  double g[3] = {0.0, 0.0, 0.0};
  double diag[3] = {0.0, 0.0, 0.0};
  for (int k = 0; k < dim; ++k) {
    const double w = std::abs(parts.z[k]) / rho;
    const double w_pm2 = p == 2.0 ? 1.0 : std::pow(w, p - 2.0);
    diag[k] = w_pm2;
    g[k] = std::copysign(w_pm2 * w, parts.z[k]);
  }
  // chain rule through z = y / a; the Hessian is symmetric (both products commute exactly)
  const double scale = (p - 1.0) / rho;
  for (int k = 0; k < dim; ++k) {
    out.gradient[k] = g[k] / a[k];
    out.hessian(k, k) = ((diag[k] - g[k] * g[k]) * scale) / (a[k] * a[k]);
    for (int m = k + 1; m < dim; ++m) {
      const double h = ((0.0 - g[k] * g[m]) * scale) / (a[k] * a[m]);
      out.hessian(k, m) = h;
      out.hessian(m, k) = h;
    }
  }
}

/// n with its z component dropped in 2D.
Vec3 PlanarNormal(const RegionRow& row, int dim) {
  Vec3 n = row.normal;
  ProjectToDim(dim, n);
  return n;
}

/// n . (T - c) - d over the first dim components (z of both dropped in 2D, as ProjectToDim).
double HalfSpaceValue(const RegionRow& row, const Vec3& T, int dim) {
  Vec3 y = T - row.centre;
  ProjectToDim(dim, y);
  return PlanarNormal(row, dim).dot(y) - row.offset;
}

}  // namespace

bool EvaluateRowIfViolated(const RegionRow& row, const Vec3& T, int dim, RowEval& out) {
  switch (row.shape) {
    case RowShape::kSuperellipsoid: {
      const PNormParts parts = ScaledNorm(row, T, dim);
      out.value = row.outside ? 1.0 - parts.rho : parts.rho - 1.0;
      if (!(out.value > 0.0)) break;
      PNormDerivatives(parts, row.semi_axes, row.exponent, dim, out);
      if (row.outside) {
        out.gradient = -out.gradient;
        out.hessian = -out.hessian;
      }
      return true;
    }
    case RowShape::kHalfSpace: {
      out.value = HalfSpaceValue(row, T, dim);
      if (!(out.value > 0.0)) break;
      out.gradient = PlanarNormal(row, dim);
      out.hessian.setZero();
      return true;
    }
  }
  out.gradient.setZero();
  out.hessian.setZero();
  return false;
}

RowEval EvaluateRow(const RegionRow& row, const Vec3& T, int dim) {
  RowEval out;
  switch (row.shape) {
    case RowShape::kSuperellipsoid: {
      const PNormParts parts = ScaledNorm(row, T, dim);
      PNormDerivatives(parts, row.semi_axes, row.exponent, dim, out);
      if (row.outside) {
        out.value = 1.0 - parts.rho;
        out.gradient = -out.gradient;
        out.hessian = -out.hessian;
      } else {
        out.value = parts.rho - 1.0;
      }
      break;
    }
    case RowShape::kHalfSpace:
      out.value = HalfSpaceValue(row, T, dim);
      out.gradient = PlanarNormal(row, dim);
      break;
  }
  return out;
}

double RowValue(const RegionRow& row, const Vec3& T, int dim) {
  switch (row.shape) {
    case RowShape::kSuperellipsoid: {
      const double rho = ScaledNorm(row, T, dim).rho;
      return row.outside ? 1.0 - rho : rho - 1.0;
    }
    case RowShape::kHalfSpace:
      return HalfSpaceValue(row, T, dim);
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
