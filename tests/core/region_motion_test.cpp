// Tests for core/region_motion: Abar(t) = Rotation * Shear * Scale and A = Abar^-1 with their
// first and second time derivatives against central differences, in 2D and 3D motions that
// combine rotation, scaling, shear and translation; the planar embedding; the singular
// transform error; and ValidateMotion.
#include "core/region_motion.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tests/core/test_util.h"

namespace rt {
namespace {

using testing::CentralDiffMat;
using testing::CentralDiffVec;
using testing::RelErr;

constexpr double kH = 1e-5;
constexpr double kTol = 1e-7;

RegionMotion Motion2D() {
  RegionMotion m;
  m.dim = 2;
  m.origin[0] = TimeFunction::Ramp(1.0, 0.4) + TimeFunction::Sinusoid(0.0, 0.5, 0.2, 0.1);
  m.origin[1] = TimeFunction::Sinusoid(-2.0, 1.0, 0.15, 1.0);
  m.rotation_angle = TimeFunction::Ramp(0.3, 0.25) + TimeFunction::Sinusoid(0.0, 0.4, 0.3, 0.0);
  m.scale[0] = TimeFunction::Sinusoid(1.5, 0.4, 0.1, 0.3);
  m.scale[1] = TimeFunction::SmoothStep(0.8, 1.6, 0.5, 4.0);
  m.shear[0] = TimeFunction::Sinusoid(0.1, 0.3, 0.25, 0.5);
  return m;
}

RegionMotion Motion3D() {
  RegionMotion m;
  m.dim = 3;
  m.origin[0] = TimeFunction::Ramp(0.5, -0.3);
  m.origin[1] = TimeFunction::Sinusoid(0.0, 1.5, 0.1, 0.0);
  m.origin[2] = TimeFunction::Spline({0.0, 1.0, 3.0, 5.0}, {0.0, 1.0, 0.5, 2.0});
  m.rotation_angle = TimeFunction::Sinusoid(0.2, 1.1, 0.12, 0.4) + TimeFunction::Ramp(0.0, 0.2);
  m.rotation_axis = Vec3(1.0, -2.0, 0.5).normalized();
  m.scale[0] = TimeFunction::Sinusoid(1.2, 0.3, 0.2, 0.0);
  m.scale[1] = TimeFunction::Ramp(0.7, 0.1);
  m.scale[2] = TimeFunction::SmoothStep(1.0, 2.0, 1.0, 3.0);
  m.shear[0] = TimeFunction::Sinusoid(0.0, 0.4, 0.2, 0.2);
  m.shear[1] = TimeFunction::Ramp(-0.2, 0.05);
  m.shear[2] = TimeFunction::Sinusoid(0.3, 0.2, 0.3, 1.2);
  return m;
}

void ExpectFrameDerivativesMatch(const RegionMotion& motion, double t) {
  SCOPED_TRACE(::testing::Message() << "dim " << motion.dim << ", t = " << t);
  const RegionFrame f = EvaluateMotion(motion, t);
  auto frame = [&](double u) { return EvaluateMotion(motion, u); };
  const Mat3 A_dot = CentralDiffMat([&](double u) { return frame(u).A; }, t, kH);
  const Mat3 A_ddot = CentralDiffMat([&](double u) { return frame(u).A_dot; }, t, kH);
  const Mat3 Ab_dot = CentralDiffMat([&](double u) { return frame(u).A_bar; }, t, kH);
  const Mat3 Ab_ddot = CentralDiffMat([&](double u) { return frame(u).A_bar_dot; }, t, kH);
  const Vec3 o_dot = CentralDiffVec([&](double u) { return frame(u).origin; }, t, kH);
  const Vec3 o_ddot = CentralDiffVec([&](double u) { return frame(u).origin_dot; }, t, kH);
  EXPECT_LT(RelErr(f.A_dot, A_dot), kTol) << f.A_dot << "\nvs FD\n" << A_dot;
  EXPECT_LT(RelErr(f.A_ddot, A_ddot), kTol) << f.A_ddot << "\nvs FD\n" << A_ddot;
  EXPECT_LT(RelErr(f.A_bar_dot, Ab_dot), kTol) << f.A_bar_dot << "\nvs FD\n" << Ab_dot;
  EXPECT_LT(RelErr(f.A_bar_ddot, Ab_ddot), kTol) << f.A_bar_ddot << "\nvs FD\n" << Ab_ddot;
  EXPECT_LT(RelErr(f.origin_dot, o_dot), kTol);
  EXPECT_LT(RelErr(f.origin_ddot, o_ddot), kTol);
  // A is the inverse of Abar
  EXPECT_LT((f.A * f.A_bar - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((f.A_bar * f.A - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  // the derivatives are not trivially zero (the motion really moves at this t)
  EXPECT_GT(f.A_dot.cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_GT(f.A_ddot.cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_EQ(f.time, t);
}

TEST(RegionMotion, Derivatives2D) {
  const RegionMotion m = Motion2D();
  for (double t : {0.0, 0.3, 1.1, 2.7, 3.9, 6.0}) ExpectFrameDerivativesMatch(m, t);
}

TEST(RegionMotion, Derivatives3D) {
  const RegionMotion m = Motion3D();
  for (double t : {0.1, 0.4, 1.5, 2.2, 3.7, 6.5}) ExpectFrameDerivativesMatch(m, t);
}

TEST(RegionMotion, PlanarEmbeddingHasIdentityZ) {
  const RegionMotion m = Motion2D();
  for (double t : {0.0, 1.3, 4.4}) {
    const RegionFrame f = EvaluateMotion(m, t);
    for (const Mat3* a : {&f.A, &f.A_bar}) {
      EXPECT_EQ((*a)(2, 2), 1.0);
      EXPECT_EQ((*a)(0, 2), 0.0);
      EXPECT_EQ((*a)(1, 2), 0.0);
      EXPECT_EQ((*a)(2, 0), 0.0);
      EXPECT_EQ((*a)(2, 1), 0.0);
    }
    for (const Mat3* a : {&f.A_dot, &f.A_ddot, &f.A_bar_dot, &f.A_bar_ddot}) {
      EXPECT_EQ(a->row(2).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_EQ(a->col(2).cwiseAbs().maxCoeff(), 0.0);
    }
    EXPECT_EQ(f.origin.z(), 0.0);
    EXPECT_EQ(f.origin_dot.z(), 0.0);
    EXPECT_EQ(f.origin_ddot.z(), 0.0);
  }
}

TEST(RegionMotion, CompositionOrderIsRotationShearScale) {
  // Abar = Rot(theta) * Shear(h) * Scale(sx, sy), checked against explicit matrices in 2D
  RegionMotion m;
  m.dim = 2;
  const double theta = 0.7, h = 0.4, sx = 2.0, sy = 0.5;
  m.rotation_angle = TimeFunction::Constant(theta);
  m.shear[0] = TimeFunction::Constant(h);
  m.scale[0] = TimeFunction::Constant(sx);
  m.scale[1] = TimeFunction::Constant(sy);
  m.origin[0] = TimeFunction::Constant(3.0);
  m.origin[1] = TimeFunction::Constant(-1.0);
  Mat3 rot = Mat3::Identity(), shear = Mat3::Identity(), scale = Mat3::Identity();
  rot.topLeftCorner<2, 2>() << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  shear(0, 1) = h;
  scale(0, 0) = sx;
  scale(1, 1) = sy;
  const RegionFrame f = EvaluateMotion(m, 1.0);
  EXPECT_LT((f.A_bar - rot * shear * scale).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(f.A_dot, Mat3::Zero());
  EXPECT_EQ(f.A_ddot, Mat3::Zero());
  EXPECT_EQ(f.origin, Vec3(3.0, -1.0, 0.0));
  // T maps the world point Abar y + x_o back to y
  const Vec3 y(0.3, -0.8, 0.0);
  const Vec3 x = f.A_bar * y + f.origin;
  EXPECT_LT((f.A * (x - f.origin) - y).norm(), 1e-14);
}

TEST(RegionMotion, RotationAboutAxisIn3D) {
  // a rotation of pi/2 about z maps x to y; about a general axis it keeps the axis fixed
  RegionMotion m;
  m.dim = 3;
  m.rotation_angle = TimeFunction::Constant(std::numbers::pi / 2.0);
  m.rotation_axis = Vec3::UnitZ();
  EXPECT_LT((EvaluateMotion(m, 0.0).A_bar * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-15);
  m.rotation_axis = Vec3(1.0, 1.0, 1.0).normalized();
  m.rotation_angle = TimeFunction::Ramp(0.0, 0.8);
  const RegionFrame f = EvaluateMotion(m, 1.3);
  EXPECT_LT((f.A_bar * m.rotation_axis - m.rotation_axis).norm(), 1e-14);
  EXPECT_LT((f.A_bar.transpose() * f.A_bar - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_NEAR(f.A_bar.determinant(), 1.0, 1e-14);
  // a third of a turn about (1,1,1) permutes the axes
  m.rotation_angle = TimeFunction::Constant(2.0 * std::numbers::pi / 3.0);
  EXPECT_LT((EvaluateMotion(m, 0.0).A_bar * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-14);
}

TEST(RegionMotion, SingularScaleThrowsNamingTimeAndParameter) {
  RegionMotion m;
  m.dim = 2;
  m.scale[1] = TimeFunction::Ramp(1.0, -0.5);  // zero at t = 2
  EXPECT_NO_THROW(EvaluateMotion(m, 1.9));
  try {
    EvaluateMotion(m, 2.0);
    FAIL() << "expected SingularTransformError";
  } catch (const SingularTransformError& e) {
    EXPECT_EQ(e.time, 2.0);
    EXPECT_NE(e.parameter.find("scale[1]"), std::string::npos) << e.parameter;
    const std::string what = e.what();
    EXPECT_NE(what.find("t = 2"), std::string::npos) << what;
    EXPECT_NE(what.find("scale[1]"), std::string::npos) << what;
  }
  // 3D, the z scale
  RegionMotion m3;
  m3.dim = 3;
  m3.scale[2] = TimeFunction::Constant(0.0);
  try {
    EvaluateMotion(m3, 0.5);
    FAIL() << "expected SingularTransformError";
  } catch (const SingularTransformError& e) {
    EXPECT_EQ(e.time, 0.5);
    EXPECT_NE(e.parameter.find("scale[2]"), std::string::npos) << e.parameter;
  }
  // a 2D scene ignores the z scale
  RegionMotion planar;
  planar.dim = 2;
  planar.scale[2] = TimeFunction::Constant(0.0);
  EXPECT_NO_THROW(EvaluateMotion(planar, 0.0));
  // it is a runtime_error
  m.scale[0] = TimeFunction::Constant(0.0);
  EXPECT_THROW(EvaluateMotion(m, 0.0), std::runtime_error);
}

TEST(RegionMotion, ValidateMotion) {
  RegionMotion m;
  m.dim = 4;
  EXPECT_THROW(ValidateMotion(m), std::invalid_argument);
  m.dim = 3;
  m.rotation_axis = Vec3(1.0, 1.0, 0.0);
  try {
    ValidateMotion(m);
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rotation_axis"), std::string::npos) << e.what();
  }
  m.rotation_axis = Vec3(1.0, 1.0, 0.0).normalized();
  EXPECT_NO_THROW(ValidateMotion(m));
  m.dim = 2;  // the axis is unused in 2D
  m.rotation_axis = Vec3(5.0, 0.0, 0.0);
  EXPECT_NO_THROW(ValidateMotion(m));
}

}  // namespace
}  // namespace rt
