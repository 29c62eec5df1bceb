#include "core/region_motion.h"

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "core/validation_error.h"

namespace rt {
namespace {

/// A matrix-valued function sampled with its first two time derivatives.
struct MatSample {
  Mat3 m, dm, ddm;
};

/// Product rule, to second order: (PQ)'' = P''Q + 2P'Q' + PQ''.
MatSample Multiply(const MatSample& p, const MatSample& q) {
  return {p.m * q.m, p.dm * q.m + p.m * q.dm, p.ddm * q.m + 2.0 * p.dm * q.dm + p.m * q.ddm};
}

Mat3 Skew(const Vec3& k) {
  Mat3 s;
  s << 0.0, -k.z(), k.y(), k.z(), 0.0, -k.x(), -k.y(), k.x(), 0.0;
  return s;
}

std::string FormatTime(double t) {
  std::ostringstream out;
  out << t;
  return out.str();
}

}  // namespace

SingularTransformError::SingularTransformError(double t, const std::string& param)
    : std::runtime_error("region transform Abar is singular at t = " + FormatTime(t) +
                         " s: " + param + " is zero"),
      time(t),
      parameter(param) {}

void ValidateMotion(const RegionMotion& motion) {
  if (motion.dim != 2 && motion.dim != 3)
    throw ValidationError(ValidationSubject::kMotion, "dim", "region motion: dim must be 2 or 3");
  if (motion.dim == 3 && std::abs(motion.rotation_axis.norm() - 1.0) > 1e-9)
    throw ValidationError(ValidationSubject::kMotion, "rotation_axis",
                          "region motion: rotation_axis must be a unit vector");
}

RegionFrame EvaluateMotion(const RegionMotion& motion, double t) {
  const int dim = motion.dim;
  const Vec3 axis = dim == 2 ? Vec3::UnitZ() : motion.rotation_axis;

  // rotation: R = exp(theta K), R' = theta' K R, R'' = (theta'' K + theta'^2 K^2) R
  const TimeSample angle = motion.rotation_angle.Eval(t);
  const Mat3 K = Skew(axis);
  const Mat3 K2 = K * K;
  MatSample rotation;
  rotation.m = Mat3::Identity() + std::sin(angle.value) * K + (1.0 - std::cos(angle.value)) * K2;
  rotation.dm = angle.rate * K * rotation.m;
  rotation.ddm = (angle.accel * K + angle.rate * angle.rate * K2) * rotation.m;

  // shear: unit upper triangle (xy, xz, yz)
  MatSample shear{Mat3::Identity(), Mat3::Zero(), Mat3::Zero()};
  const int shear_count = dim == 2 ? 1 : 3;
  static constexpr int kRow[3] = {0, 0, 1};
  static constexpr int kCol[3] = {1, 2, 2};
  for (int k = 0; k < shear_count; ++k) {
    const TimeSample h = motion.shear[k].Eval(t);
    shear.m(kRow[k], kCol[k]) = h.value;
    shear.dm(kRow[k], kCol[k]) = h.rate;
    shear.ddm(kRow[k], kCol[k]) = h.accel;
  }

  // scale: diagonal; the z scale of a 2D scene stays 1
  MatSample scale{Mat3::Identity(), Mat3::Zero(), Mat3::Zero()};
  static const char* kScaleName[3] = {"scale[0] (x)", "scale[1] (y)", "scale[2] (z)"};
  for (int k = 0; k < dim; ++k) {
    const TimeSample s = motion.scale[k].Eval(t);
    if (!(std::abs(s.value) > 1e-12) || !std::isfinite(s.value))
      throw SingularTransformError(t, kScaleName[k]);
    scale.m(k, k) = s.value;
    scale.dm(k, k) = s.rate;
    scale.ddm(k, k) = s.accel;
  }

  const MatSample a_bar = Multiply(Multiply(rotation, shear), scale);

  RegionFrame frame;
  frame.time = t;
  frame.A_bar = a_bar.m;
  frame.A_bar_dot = a_bar.dm;
  frame.A_bar_ddot = a_bar.ddm;
  // A = Abar^-1 (Eigen inverts 3x3 matrices by cofactors)
  frame.A = a_bar.m.inverse();
  // A' = -A Abar' A,  A'' = -A' Abar' A - A Abar'' A - A Abar' A'
  frame.A_dot = -frame.A * a_bar.dm * frame.A;
  frame.A_ddot = -frame.A_dot * a_bar.dm * frame.A - frame.A * a_bar.ddm * frame.A -
                 frame.A * a_bar.dm * frame.A_dot;

  for (int k = 0; k < 3; ++k) {
    const TimeSample o = k < dim ? motion.origin[k].Eval(t) : TimeSample{};
    frame.origin[k] = o.value;
    frame.origin_dot[k] = o.rate;
    frame.origin_ddot[k] = o.accel;
  }
  if (dim == 2) {
    // keep the planar embedding exact: z rows and columns of the derivatives vanish
    for (Mat3* m : {&frame.A_bar_dot, &frame.A_bar_ddot, &frame.A_dot, &frame.A_ddot})
      ProjectToDim(2, *m);
    frame.A(2, 0) = frame.A(2, 1) = frame.A(0, 2) = frame.A(1, 2) = 0.0;
    frame.A(2, 2) = 1.0;
  }
  return frame;
}

}  // namespace rt
