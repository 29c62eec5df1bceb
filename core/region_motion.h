#pragma once
/// Motion and deformation of the desired region (paper eq. (2) and Appendix A).
///
/// The world region is { Abar(t) y + x_o(t) : y inside the normalised region }, with
///   Abar(t) = Rotation(t) * Shear(t) * Scale(t)
/// (scale first, then shear, then rotate). The controller uses A(t) = Abar(t)^-1 and
/// T(x, t) = A(t) (x - x_o(t)).
#include <array>
#include <stdexcept>
#include <string>

#include "core/time_function.h"
#include "core/types.h"

namespace rt {

/// Parameters of the region's motion: each scalar is a function of time.
struct RegionMotion {
  int dim = 2;
  std::array<TimeFunction, 3> origin;  ///< x_o(t) per axis, m (z unused in 2D)
  TimeFunction rotation_angle;         ///< rad, about rotation_axis (z in 2D)
  Vec3 rotation_axis = Vec3::UnitZ();  ///< unit axis, 3D only
  std::array<TimeFunction, 3> scale = {TimeFunction::Constant(1.0), TimeFunction::Constant(1.0),
                                       TimeFunction::Constant(1.0)};  ///< per-axis scale, 1
  std::array<TimeFunction, 3> shear;  ///< shear xy, xz, yz (upper triangle), 1; 2D uses xy only
};

/// The region's frame and its derivatives at one instant.
struct RegionFrame {
  double time = 0.0;
  Mat3 A_bar, A_bar_dot, A_bar_ddot;     ///< Abar and derivatives (Abar = A^-1)
  Mat3 A, A_dot, A_ddot;                 ///< A = Abar^-1 and derivatives
  Vec3 origin, origin_dot, origin_ddot;  ///< x_o, xdot_o, xddot_o (m, m/s, m/s^2)
};

/// Thrown when Abar(t) is singular; names the time and the parameter responsible.
class SingularTransformError : public std::runtime_error {
 public:
  SingularTransformError(double time, const std::string& parameter);
  double time;
  std::string parameter;
};

/// Evaluates the frame at t. Throws SingularTransformError when a scale factor vanishes.
RegionFrame EvaluateMotion(const RegionMotion& motion, double t);

/// Validates the motion's static parameters (unit axis, dim); throws ValidationError.
void ValidateMotion(const RegionMotion& motion);

}  // namespace rt
