#pragma once
/// The environment variables regiontrack reads, parsed strictly in one place: a set variable
/// holds a valid value or is an error that names it (never ignored, never half-read).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace rt {

/// A bad value of an environment variable: "environment variable NAME='value': rule". The
/// command line exits 2 on it; Python raises ValueError.
class EnvironmentError : public std::invalid_argument {
 public:
  EnvironmentError(const std::string& name, const std::string& value, const std::string& rule);
};

/// Environment variable `name` as a finite decimal number > 0 (as "2e9" or "1500000000"), or
/// nullopt when it is unset. Any other value, the empty string included, throws
/// EnvironmentError naming `unit` ("bytes").
std::optional<double> EnvPositiveNumber(const char* name, const char* unit);

/// Environment variable `name` as a decimal integer in [0, max] (digits only), or nullopt when
/// it is unset. Any other value, the empty string included, throws EnvironmentError.
std::optional<int64_t> EnvCount(const char* name, int64_t max);

/// Environment variable `name` as the path of an existing directory, or nullopt when it is
/// unset. Any other value, the empty string included, throws EnvironmentError.
std::optional<std::string> EnvDirectory(const char* name);

}  // namespace rt
