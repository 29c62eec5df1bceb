#pragma once
/// Rows f_l(T - c_l) of the desired region in normalised coordinates T (paper eq. (2)).
///
/// A point T is inside the region when every row is <= 0 (an intersection of rows; a ring
/// is two rows). Every shape is written as a norm minus one, f = |y|_p,a - 1, so that its
/// gradient is bounded (|grad f| <= 1 / min semi-axis away from the centre): the paper's
/// bounded-force claim (Remark 1) rests on that.
///
///   superellipsoid (ellipse/ellipsoid when p = 2):  f(y) = (sum_k |y_k / a_k|^p)^(1/p) - 1
///   outside of a superellipsoid (inner ring row):    f(y) = 1 - (sum_k |y_k / a_k|^p)^(1/p)
///   half-space:                                      f(y) = n . y - d  (n unit)
///
/// At the centre y = 0 a norm is not differentiable; there the row returns gradient and
/// Hessian zero (an inside row is -1 there, so the potential never uses it).
#include <vector>

#include "core/types.h"

namespace rt {

enum class RowShape { kSuperellipsoid, kHalfSpace };

/// One row of the region. Units are those of T (m when Abar is dimensionless).
struct RegionRow {
  RowShape shape = RowShape::kSuperellipsoid;
  Vec3 centre = Vec3::Zero();     ///< c_l
  Vec3 semi_axes = Vec3::Ones();  ///< a_k > 0 (superellipsoid)
  double exponent = 2.0;          ///< p >= 2 (superellipsoid); 2 is an ellipse
  bool outside = false;           ///< true: the row is the superellipsoid's outside
  Vec3 normal = Vec3::UnitX();    ///< unit n (half-space)
  double offset = 0.0;            ///< d (half-space)
};

/// Value, gradient and Hessian of a row with respect to T.
struct RowEval {
  double value = 0.0;
  Vec3 gradient = Vec3::Zero();
  Mat3 hessian = Mat3::Zero();
};

/// The normalised desired region: the rows and the dimension they live in.
struct Region {
  int dim = 2;
  std::vector<RegionRow> rows;
};

/// f_l(T - c_l) with gradient and Hessian; z parts are zero in 2D.
RowEval EvaluateRow(const RegionRow& row, const Vec3& T, int dim);
/// f_l(T - c_l) into out.value and, only when f_l > 0 (the row is violated), its gradient and
/// Hessian (zero otherwise); returns f_l > 0. The same arithmetic as RowValue and EvaluateRow
/// (bit for bit) from one evaluation of the norm: what the potentials and the region distance
/// use, since only violated rows enter them.
bool EvaluateRowIfViolated(const RegionRow& row, const Vec3& T, int dim, RowEval& out);
/// f_l(T - c_l) only (cheaper; used for inside tests and rendering).
double RowValue(const RegionRow& row, const Vec3& T, int dim);
/// max_l f_l(T - c_l): <= 0 inside.
double MaxRowValue(const Region& region, const Vec3& T);

/// Ellipse/ellipsoid row.
RegionRow MakeEllipsoid(const Vec3& centre, const Vec3& semi_axes);
/// Superellipse/superellipsoid row (rounded rectangle/box), exponent p >= 2.
RegionRow MakeSuperellipsoid(const Vec3& centre, const Vec3& semi_axes, double exponent);
/// Half-space row n . (T - c) - d <= 0; n is normalised here.
RegionRow MakeHalfSpace(const Vec3& centre, const Vec3& normal, double offset);
/// Annulus/shell between two ellipses/ellipsoids: two rows (inside outer, outside inner).
std::vector<RegionRow> MakeAnnulus(const Vec3& centre, const Vec3& inner_semi_axes,
                                   const Vec3& outer_semi_axes);

/// Throws ValidationError (core/validation_error.h) naming the broken rule and row (non-positive
/// axis, p < 2, zero normal, dim not 2 or 3, no rows).
void ValidateRegion(const Region& region);

}  // namespace rt
