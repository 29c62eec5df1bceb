#include "core/environment.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace rt {

EnvironmentError::EnvironmentError(const std::string& name, const std::string& value,
                                   const std::string& rule)
    : std::invalid_argument("environment variable " + name + "='" + value + "': " + rule) {}

std::optional<double> EnvPositiveNumber(const char* name, const char* unit) {
  const char* text = std::getenv(name);
  if (!text) return std::nullopt;
  const std::string value(text);
  // from_chars: no sign characters, no spaces, no locale; "nan" and "inf" parse and are refused
  double number = 0.0;
  const char* end = value.data() + value.size();
  const auto [stop, error] = std::from_chars(value.data(), end, number);
  if (value.empty() || error != std::errc() || stop != end || !std::isfinite(number) ||
      !(number > 0.0))
    throw EnvironmentError(
        name, value,
        std::string("must be a finite number of ") + unit + " > 0 (unset it " + "for the default)");
  return number;
}

std::optional<int64_t> EnvCount(const char* name, int64_t max) {
  const char* text = std::getenv(name);
  if (!text) return std::nullopt;
  const std::string value(text);
  int64_t number = 0;
  const char* end = value.data() + value.size();
  const auto [stop, error] = std::from_chars(value.data(), end, number);
  if (value.empty() || value.front() == '-' || error != std::errc() || stop != end || number > max)
    throw EnvironmentError(name, value, "must be an integer in [0, " + std::to_string(max) + "]");
  return number;
}

std::optional<std::string> EnvDirectory(const char* name) {
  const char* text = std::getenv(name);
  if (!text) return std::nullopt;
  const std::string value(text);
  std::error_code ec;
  if (value.empty() || !std::filesystem::is_directory(value, ec))
    throw EnvironmentError(name, value,
                           "must name an existing directory (unset it for the default)");
  return value;
}

}  // namespace rt
