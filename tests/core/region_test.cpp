// Tests for core/region: value, gradient and Hessian of every row shape (ellipse and
// superellipse p = 2, 4, 7 in 2D and 3D, their outsides, half-spaces, annulus rows) against
// central differences at random points away from the centre; the bound |grad f| <= 1 / min
// semi-axis; zero z rows and columns in 2D; closed-form values; and ValidateRegion's errors.
#include "core/region.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/core/test_util.h"

namespace rt {
namespace {

using testing::FdGradient;
using testing::FdJacobian;
using testing::RandomVec;
using testing::RelErr;

constexpr double kH = 1e-5;
constexpr double kTol = 1e-6;

struct NamedRow {
  std::string name;
  RegionRow row;
  int dim;
};

std::vector<NamedRow> AllRows() {
  std::vector<NamedRow> rows;
  const Vec3 c2(0.4, -0.7, 0.0), c3(-0.3, 0.5, 1.2);
  const Vec3 a2(2.0, 0.8, 1.0), a3(1.5, 0.7, 2.2);
  rows.push_back({"ellipse 2D", MakeEllipsoid(c2, a2), 2});
  rows.push_back({"ellipsoid 3D", MakeEllipsoid(c3, a3), 3});
  for (double p : {2.0, 4.0, 7.0}) {
    rows.push_back({"superellipse 2D p=" + std::to_string(p), MakeSuperellipsoid(c2, a2, p), 2});
    rows.push_back({"superellipsoid 3D p=" + std::to_string(p), MakeSuperellipsoid(c3, a3, p), 3});
    RegionRow out2 = MakeSuperellipsoid(c2, a2, p);
    out2.outside = true;
    rows.push_back({"outside superellipse 2D p=" + std::to_string(p), out2, 2});
    RegionRow out3 = MakeSuperellipsoid(c3, a3, p);
    out3.outside = true;
    rows.push_back({"outside superellipsoid 3D p=" + std::to_string(p), out3, 3});
  }
  rows.push_back({"half-space 2D", MakeHalfSpace(c2, Vec3(1.0, -2.0, 0.0), 0.3), 2});
  rows.push_back({"half-space 3D", MakeHalfSpace(c3, Vec3(0.5, 1.0, -1.5), -0.2), 3});
  const std::vector<RegionRow> ring2 = MakeAnnulus(c2, Vec3(1.0, 0.5, 1.0), a2);
  rows.push_back({"annulus 2D outer", ring2[0], 2});
  rows.push_back({"annulus 2D inner", ring2[1], 2});
  const std::vector<RegionRow> ring3 = MakeAnnulus(c3, Vec3(0.8, 0.4, 1.1), a3);
  rows.push_back({"annulus 3D outer", ring3[0], 3});
  rows.push_back({"annulus 3D inner", ring3[1], 3});
  return rows;
}

double MinSemiAxis(const RegionRow& row, int dim) {
  return dim == 2 ? std::min(row.semi_axes.x(), row.semi_axes.y()) : row.semi_axes.minCoeff();
}

TEST(Region, RowDerivativesMatchFiniteDifferences) {
  SplitMix64 rng(12345);
  for (const NamedRow& nr : AllRows()) {
    SCOPED_TRACE(nr.name);
    const int dim = nr.dim;
    int tested = 0;
    while (tested < 40) {
      const Vec3 offset = RandomVec(rng, -4.0, 4.0, dim);
      const Vec3 T = nr.row.centre + offset;
      if (nr.row.shape == RowShape::kSuperellipsoid &&
          offset.cwiseQuotient(nr.row.semi_axes).norm() < 0.1)  // offset.z() = 0 in 2D
        continue;  // away from the centre, where the norm is not differentiable
      ++tested;
      const RowEval e = EvaluateRow(nr.row, T, dim);
      EXPECT_NEAR(e.value, RowValue(nr.row, T, dim), 1e-14 * std::max(1.0, std::abs(e.value)));
      const Vec3 grad_fd =
          FdGradient([&](const Vec3& p) { return RowValue(nr.row, p, dim); }, T, dim, kH);
      const Mat3 hess_fd = FdJacobian(
          [&](const Vec3& p) { return EvaluateRow(nr.row, p, dim).gradient; }, T, dim, kH);
      EXPECT_LT(RelErr(e.gradient, grad_fd), kTol) << "T = " << T.transpose();
      EXPECT_LT(RelErr(e.hessian, hess_fd), kTol) << "T = " << T.transpose() << "\n"
                                                  << e.hessian << "\nvs FD\n"
                                                  << hess_fd;
      EXPECT_LT((e.hessian - e.hessian.transpose()).cwiseAbs().maxCoeff(), 1e-12);
      if (dim == 2) {
        EXPECT_EQ(e.gradient.z(), 0.0);
        EXPECT_EQ(e.hessian.row(2).cwiseAbs().maxCoeff(), 0.0);
        EXPECT_EQ(e.hessian.col(2).cwiseAbs().maxCoeff(), 0.0);
      }
    }
  }
}

/// The rows' arithmetic as written before the single-evaluation rewrite: Eigen's 2-norm of a
/// 16-byte aligned z.head(dim) (where the compiler had placed it), the Hessian from Eigen's outer
/// product; kept here to pin the rewrite's results bit for bit.
/// Eigen's norm of z.head(dim), out of line as it was (GCC's -Warray-bounds misreads it inlined).
[[gnu::noinline]] double HeadNorm(const Vec3& z, int dim) { return z.head(dim).norm(); }

RowEval PreviousRowArithmetic(const RegionRow& row, const Vec3& T, int dim) {
  Vec3 y = T - row.centre;
  ProjectToDim(dim, y);
  RowEval out;
  if (row.shape == RowShape::kHalfSpace) {
    Vec3 n = row.normal;
    ProjectToDim(dim, n);
    out.value = n.dot(y) - row.offset;
    out.gradient = n;
    return out;
  }
  const Vec3& a = row.semi_axes;
  const double p = row.exponent;
  alignas(16) Vec3 z = Vec3::Zero();
  for (int k = 0; k < dim; ++k) z[k] = y[k] / a[k];
  double largest = 0.0, rho = 0.0;
  for (int k = 0; k < dim; ++k) largest = std::max(largest, std::abs(z[k]));
  if (largest != 0.0) {
    if (p == 2.0 && largest > 1e-150 && largest < 1e150) {
      rho = HeadNorm(z, dim);  // z is 16-byte aligned
    } else {
      double sum = 0.0;
      for (int k = 0; k < dim; ++k) sum += std::pow(std::abs(z[k]) / largest, p);
      rho = largest * std::pow(sum, 1.0 / p);
    }
  }
  out.value = rho;
  if (rho != 0.0) {
    Vec3 g = Vec3::Zero(), diag = Vec3::Zero();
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
    for (int k = 0; k < dim; ++k) {
      out.gradient[k] = g[k] / a[k];
      for (int m = 0; m < dim; ++m) out.hessian(k, m) = hz(k, m) / (a[k] * a[m]);
    }
  }
  if (row.outside) {
    out.value = 1.0 - out.value;
    out.gradient = -out.gradient;
    out.hessian = -out.hessian;
  } else {
    out.value -= 1.0;
  }
  return out;
}

uint64_t Bits(double x) { return std::bit_cast<uint64_t>(x); }

void ExpectSameBits(const RowEval& got, const RowEval& want, bool derivatives) {
  EXPECT_EQ(Bits(got.value), Bits(want.value)) << got.value << " " << want.value;
  if (!derivatives) return;
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(Bits(got.gradient[k]), Bits(want.gradient[k])) << "gradient " << k;
    for (int m = 0; m < 3; ++m)
      EXPECT_EQ(Bits(got.hessian(k, m)), Bits(want.hessian(k, m))) << "hessian " << k << m;
  }
}

TEST(Region, OneEvaluationPerRowIsBitIdenticalToThePreviousArithmetic) {
  // EvaluateRow, RowValue and EvaluateRowIfViolated against the previous formulation, inside
  // and outside every row, at its centre and at huge and tiny offsets (the scaled p-norm)
  SplitMix64 rng(2024);
  for (const NamedRow& nr : AllRows()) {
    SCOPED_TRACE(nr.name);
    std::vector<Vec3> points = {nr.row.centre, nr.row.centre + Vec3(1e200, -3e199, 2e199),
                                nr.row.centre + Vec3(1e-200, 2e-201, -1e-200)};
    for (int k = 0; k < 400; ++k)
      points.push_back(nr.row.centre + RandomVec(rng, -1.6, 1.6, 3).cwiseProduct(nr.row.semi_axes));
    int violated = 0;
    for (const Vec3& T : points) {
      const RowEval want = PreviousRowArithmetic(nr.row, T, nr.dim);
      ExpectSameBits(EvaluateRow(nr.row, T, nr.dim), want, true);
      EXPECT_EQ(Bits(RowValue(nr.row, T, nr.dim)), Bits(want.value));
      RowEval f;
      const bool v = EvaluateRowIfViolated(nr.row, T, nr.dim, f);
      EXPECT_EQ(v, want.value > 0.0);
      ExpectSameBits(f, want, v);
      violated += v;
    }
    EXPECT_GT(violated, 10);  // both branches are exercised
    EXPECT_LT(violated, static_cast<int>(points.size()) - 10);
  }
}

TEST(Region, TwoDimensionalRowsIgnoreZ) {
  SplitMix64 rng(7);
  for (const NamedRow& nr : AllRows()) {
    if (nr.dim != 2) continue;
    SCOPED_TRACE(nr.name);
    for (int k = 0; k < 10; ++k) {
      const Vec3 T = nr.row.centre + RandomVec(rng, -3.0, 3.0, 2);
      Vec3 T_lifted = T;
      T_lifted.z() = rng.Uniform(-5.0, 5.0);
      const RowEval flat = EvaluateRow(nr.row, T, 2);
      const RowEval lifted = EvaluateRow(nr.row, T_lifted, 2);
      EXPECT_EQ(flat.value, lifted.value);
      EXPECT_EQ(flat.gradient, lifted.gradient);
      EXPECT_EQ(flat.hessian, lifted.hessian);
      EXPECT_EQ(RowValue(nr.row, T_lifted, 2), flat.value);
    }
  }
}

TEST(Region, GradientNormBoundedByInverseMinSemiAxis) {
  SplitMix64 rng(99);
  for (const NamedRow& nr : AllRows()) {
    SCOPED_TRACE(nr.name);
    const int dim = nr.dim;
    const double bound =
        nr.row.shape == RowShape::kSuperellipsoid ? 1.0 / MinSemiAxis(nr.row, dim) : 1.0;
    double largest = 0.0;
    for (int k = 0; k < 2000; ++k) {
      // near and far: radii from 0.01 to 100 semi-axes
      const double scale = std::pow(10.0, rng.Uniform(-2.0, 2.0));
      const Vec3 T = nr.row.centre + scale * RandomVec(rng, -1.0, 1.0, dim);
      const double g = EvaluateRow(nr.row, T, dim).gradient.norm();
      EXPECT_LE(g, bound * (1.0 + 1e-12)) << "T = " << T.transpose();
      largest = std::max(largest, g);
    }
    // the bound is reached (along the shortest axis), so it is the right bound
    EXPECT_GT(largest, 0.9 * bound);
  }
}

TEST(Region, ClosedFormValues) {
  const RegionRow e = MakeEllipsoid(Vec3(1.0, 2.0, 0.0), Vec3(2.0, 0.5, 1.0));
  EXPECT_NEAR(RowValue(e, Vec3(3.0, 2.0, 0.0), 2), 0.0, 1e-15);   // on the boundary, x axis
  EXPECT_NEAR(RowValue(e, Vec3(1.0, 2.5, 0.0), 2), 0.0, 1e-15);   // on the boundary, y axis
  EXPECT_NEAR(RowValue(e, Vec3(5.0, 2.0, 0.0), 2), 1.0, 1e-15);   // twice the semi-axis
  EXPECT_NEAR(RowValue(e, Vec3(1.0, 2.0, 0.0), 2), -1.0, 1e-15);  // centre
  // gradient along the x axis: the unit normal over the semi-axis
  EXPECT_LT((EvaluateRow(e, Vec3(5.0, 2.0, 0.0), 2).gradient - Vec3(0.5, 0.0, 0.0)).norm(), 1e-15);
  // at the centre: value -1, gradient and Hessian zero (documented)
  const RowEval centre = EvaluateRow(e, Vec3(1.0, 2.0, 0.0), 2);
  EXPECT_EQ(centre.value, -1.0);
  EXPECT_EQ(centre.gradient, Vec3::Zero());
  EXPECT_EQ(centre.hessian, Mat3::Zero());

  // superellipse: (|x/a|^p + |y/b|^p)^(1/p) - 1
  const RegionRow s = MakeSuperellipsoid(Vec3::Zero(), Vec3(2.0, 1.0, 1.0), 4.0);
  const double expected = std::pow(std::pow(0.5, 4.0) + std::pow(0.75, 4.0), 0.25) - 1.0;
  EXPECT_NEAR(RowValue(s, Vec3(1.0, -0.75, 0.0), 2), expected, 1e-15);
  // a p = 4 superellipse is squarer than the ellipse: (0.75, 0.75) is outside the unit circle
  // but inside the unit p = 4 superellipse
  const RegionRow unit4 = MakeSuperellipsoid(Vec3::Zero(), Vec3::Ones(), 4.0);
  const RegionRow unit2 = MakeEllipsoid(Vec3::Zero(), Vec3::Ones());
  const Vec3 corner(0.75, 0.75, 0.0);
  EXPECT_GT(RowValue(unit2, corner, 2), 0.0);
  EXPECT_LT(RowValue(unit4, corner, 2), 0.0);
  // 3D ellipsoid along z
  const RegionRow e3 = MakeEllipsoid(Vec3::Zero(), Vec3(1.0, 2.0, 4.0));
  EXPECT_NEAR(RowValue(e3, Vec3(0.0, 0.0, 8.0), 3), 1.0, 1e-15);
  EXPECT_NEAR(RowValue(e3, Vec3(0.0, 0.0, 8.0), 2), -1.0, 1e-15);  // z ignored in 2D
}

TEST(Region, SuperellipseIsHomogeneousAndOverflowFree) {
  SplitMix64 rng(3);
  for (double p : {2.0, 4.0, 7.0}) {
    const RegionRow row = MakeSuperellipsoid(Vec3::Zero(), Vec3(1.5, 0.7, 2.2), p);
    for (int k = 0; k < 20; ++k) {
      const Vec3 y = RandomVec(rng, -2.0, 2.0, 3);
      const double lambda = rng.Uniform(0.1, 10.0);
      EXPECT_NEAR(RowValue(row, lambda * y, 3) + 1.0, lambda * (RowValue(row, y, 3) + 1.0),
                  1e-12 * lambda);
    }
    // huge and tiny coordinates: no overflow to inf or underflow to 0 (pow(1e200, 7) would)
    const Vec3 huge(1e200, -2e200, 0.5e200);
    const double v = RowValue(row, huge, 3);
    EXPECT_TRUE(std::isfinite(v)) << "p = " << p;
    EXPECT_NEAR((v + 1.0) / 1e200, (RowValue(row, huge / 1e200, 3) + 1.0), 1e-12);
    const RowEval e = EvaluateRow(row, huge, 3);
    EXPECT_TRUE(e.gradient.allFinite());
    EXPECT_TRUE(e.hessian.allFinite());
    EXPECT_GT(e.gradient.norm(), 0.1);
    const Vec3 tiny(1e-200, 3e-200, -2e-200);
    EXPECT_NEAR(RowValue(row, tiny, 3), -1.0, 1e-15);
    EXPECT_GT(EvaluateRow(row, tiny, 3).gradient.norm(), 0.1);  // direction still resolved
  }
}

TEST(Region, OutsideRowIsTheNegation) {
  RegionRow inside = MakeSuperellipsoid(Vec3(0.2, 0.1, -0.3), Vec3(1.0, 2.0, 0.5), 4.0);
  RegionRow outside = inside;
  outside.outside = true;
  SplitMix64 rng(5);
  for (int k = 0; k < 20; ++k) {
    const Vec3 T = RandomVec(rng, -3.0, 3.0, 3);
    const RowEval a = EvaluateRow(inside, T, 3), b = EvaluateRow(outside, T, 3);
    EXPECT_EQ(a.value, -b.value);
    EXPECT_EQ(a.gradient, -b.gradient);
    EXPECT_EQ(a.hessian, -b.hessian);
  }
}

TEST(Region, HalfSpaceNormalIsNormalised) {
  const RegionRow h = MakeHalfSpace(Vec3(1.0, 1.0, 0.0), Vec3(3.0, 4.0, 0.0), 0.5);
  EXPECT_NEAR(h.normal.norm(), 1.0, 1e-15);
  // n . (T - c) - d with n = (0.6, 0.8)
  EXPECT_NEAR(RowValue(h, Vec3(2.0, 3.0, 0.0), 2), 0.6 + 1.6 - 0.5, 1e-15);
  const RowEval e = EvaluateRow(h, Vec3(-4.0, 7.0, 0.0), 2);
  EXPECT_LT((e.gradient - Vec3(0.6, 0.8, 0.0)).norm(), 1e-15);
  EXPECT_EQ(e.hessian, Mat3::Zero());
}

TEST(Region, AnnulusIsTheRing) {
  Region ring;
  ring.dim = 2;
  ring.rows = MakeAnnulus(Vec3(1.0, 0.0, 0.0), Vec3(1.0, 1.0, 1.0), Vec3(2.0, 2.0, 1.0));
  ASSERT_EQ(ring.rows.size(), 2u);
  EXPECT_FALSE(ring.rows[0].outside);
  EXPECT_TRUE(ring.rows[1].outside);
  EXPECT_LT(MaxRowValue(ring, Vec3(2.5, 0.0, 0.0)), 0.0);             // in the ring
  EXPECT_GT(MaxRowValue(ring, Vec3(1.5, 0.0, 0.0)), 0.0);             // in the hole
  EXPECT_GT(MaxRowValue(ring, Vec3(3.5, 0.0, 0.0)), 0.0);             // beyond the outer ellipse
  EXPECT_NEAR(MaxRowValue(ring, Vec3(1.0, 1.5, 0.0)), -0.25, 1e-15);  // mid ring: both -0.25
  EXPECT_NEAR(MaxRowValue(ring, Vec3(1.0, 0.0, 0.0)), 1.0, 1e-15);    // centre of the hole
}

TEST(Region, MaxRowValueIsTheLargestRow) {
  Region region;
  region.dim = 3;
  region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(2.0, 2.0, 2.0)),
                 MakeHalfSpace(Vec3::Zero(), Vec3::UnitX(), 0.5)};
  SplitMix64 rng(11);
  for (int k = 0; k < 20; ++k) {
    const Vec3 T = RandomVec(rng, -3.0, 3.0, 3);
    EXPECT_EQ(MaxRowValue(region, T),
              std::max(RowValue(region.rows[0], T, 3), RowValue(region.rows[1], T, 3)));
  }
}

void ExpectInvalid(const Region& region, const std::string& needle) {
  try {
    ValidateRegion(region);
    FAIL() << "expected invalid_argument containing '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Region, ValidateRegion) {
  Region ok;
  ok.dim = 2;
  ok.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(1.0, 2.0, 0.0))};  // z axis unused in 2D
  EXPECT_NO_THROW(ValidateRegion(ok));

  Region r = ok;
  r.dim = 1;
  ExpectInvalid(r, "dim");
  r = ok;
  r.rows.clear();
  ExpectInvalid(r, "row");
  r = ok;
  r.rows.push_back(MakeEllipsoid(Vec3::Zero(), Vec3(1.0, -1.0, 1.0)));
  ExpectInvalid(r, "row 1");
  ExpectInvalid(r, "semi-axes");
  r = ok;
  r.rows[0].semi_axes.x() = 0.0;
  ExpectInvalid(r, "semi-axes");
  r = ok;
  r.rows[0].semi_axes.y() = std::numeric_limits<double>::infinity();
  ExpectInvalid(r, "semi-axes");
  r = ok;
  r.rows[0].exponent = 1.5;
  ExpectInvalid(r, "exponent");
  r = ok;
  r.rows[0].exponent = std::nan("");
  ExpectInvalid(r, "exponent");
  r = ok;
  r.rows[0].centre.x() = std::nan("");
  ExpectInvalid(r, "centre");
  r = ok;
  r.rows = {MakeHalfSpace(Vec3::Zero(), Vec3::Zero(), 0.0)};
  ExpectInvalid(r, "normal");
  r = ok;
  r.rows = {MakeHalfSpace(Vec3::Zero(), Vec3::UnitZ(), 0.0)};  // not in the plane
  ExpectInvalid(r, "normal");
  r = ok;
  r.rows = {MakeHalfSpace(Vec3::Zero(), Vec3::UnitY(), std::numeric_limits<double>::infinity())};
  ExpectInvalid(r, "offset");
  // 3D needs the z semi-axis
  Region r3;
  r3.dim = 3;
  r3.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(1.0, 2.0, 0.0))};
  ExpectInvalid(r3, "semi-axes");
  r3.rows[0].semi_axes.z() = 0.5;
  EXPECT_NO_THROW(ValidateRegion(r3));
}

}  // namespace
}  // namespace rt
