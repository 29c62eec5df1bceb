#pragma once
/// The error core's Validate* functions (and the time-function factories) throw: the broken
/// rule in words (what()), and as data which parameter broke it and for which robot or region
/// row. Callers map the data to their own input (the scene loader maps it to a YAML key), so
/// that rewording a message never changes where an error is reported.
#include <stdexcept>
#include <string>
#include <utility>

namespace rt {

/// What a ValidationError is about; `parameter` names a field of that struct.
enum class ValidationSubject {
  kController,    ///< ControllerModel / RobotGains ("k_g", ..., "gravity", "dim")
  kRegion,        ///< Region / RegionRow ("centre", "semi_axes", "exponent", "normal", "offset")
  kMotion,        ///< RegionMotion ("rotation_axis", "dim")
  kDisturbance,   ///< DisturbanceSpec ("bound", "direction", "frequencies_hz", ...)
  kTimeFunction,  ///< TimeFunction factories ("t1", "times", "values")
};

class ValidationError : public std::invalid_argument {
 public:
  ValidationError(ValidationSubject subject_in, std::string parameter_in,
                  const std::string& message, int index_in = -1)
      : std::invalid_argument(message),
        subject(subject_in),
        parameter(std::move(parameter_in)),
        index(index_in) {}

  ValidationSubject subject;
  std::string parameter;  ///< the field, by its name in core's struct
  int index = -1;         ///< the robot (gains) or region row (rows); -1 when not per entry
};

}  // namespace rt
