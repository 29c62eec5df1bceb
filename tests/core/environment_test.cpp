// Tests for core/environment: a set variable holds a valid value or is an error naming the
// variable, its value and the rule; nothing is ignored or half-read.
#include "core/environment.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <string>
#include <utility>

namespace rt {
namespace {

constexpr const char* kName = "REGIONTRACK_ENVIRONMENT_TEST";

/// The message EnvPositiveNumber throws for `value`, or "" when it accepts it.
std::string NumberError(const char* value) {
  setenv(kName, value, 1);
  try {
    EnvPositiveNumber(kName, "bytes");
  } catch (const EnvironmentError& e) {
    return e.what();
  }
  return "";
}

std::string CountError(const char* value, int64_t max) {
  setenv(kName, value, 1);
  try {
    EnvCount(kName, max);
  } catch (const EnvironmentError& e) {
    return e.what();
  }
  return "";
}

TEST(EnvPositiveNumber, UnsetIsNullopt) {
  unsetenv(kName);
  EXPECT_FALSE(EnvPositiveNumber(kName, "bytes").has_value());
}

TEST(EnvPositiveNumber, AcceptsFinitePositiveDecimals) {
  for (const auto& [text, value] : {std::pair{"1.0e9", 1.0e9}, std::pair{"1500000000", 1.5e9},
                                    std::pair{"0.5", 0.5}, std::pair{"2E3", 2e3}}) {
    setenv(kName, text, 1);
    const std::optional<double> got = EnvPositiveNumber(kName, "bytes");
    ASSERT_TRUE(got.has_value()) << text;
    EXPECT_EQ(*got, value) << text;
  }
}

TEST(EnvPositiveNumber, EveryOtherValueIsAnErrorNamingTheVariable) {
  for (const char* bad : {"abc", "nan", "NaN", "inf", "-inf", "infinity", "-1", "0", "-0", "",
                          " 1e9", "1e9 ", "+1e9", "1GB", "1e999", "0x10", "1,5"}) {
    const std::string message = NumberError(bad);
    EXPECT_EQ(message, std::string("environment variable ") + kName + "='" + bad +
                           "': must be a finite number of bytes > 0 (unset it for the default)")
        << bad;
  }
}

TEST(EnvCount, AcceptsDigitsUpToTheBound) {
  setenv(kName, "0", 1);
  EXPECT_EQ(EnvCount(kName, 10), 0);
  setenv(kName, "10", 1);
  EXPECT_EQ(EnvCount(kName, 10), 10);
  unsetenv(kName);
  EXPECT_FALSE(EnvCount(kName, 10).has_value());
}

TEST(EnvCount, EveryOtherValueIsAnError) {
  for (const char* bad : {"abc", "", "-1", "+1", " 1", "1 ", "1.0", "11", "99999999999999999999"})
    EXPECT_EQ(CountError(bad, 10), std::string("environment variable ") + kName + "='" + bad +
                                       "': must be an integer in [0, 10]")
        << bad;
}

TEST(EnvDirectory, AnExistingDirectoryOrAnError) {
  unsetenv(kName);
  EXPECT_FALSE(EnvDirectory(kName).has_value());
  setenv(kName, "/", 1);
  EXPECT_EQ(EnvDirectory(kName), "/");
  for (const char* bad : {"", "/nonexistent-regiontrack-directory", "/dev/null"}) {
    setenv(kName, bad, 1);
    EXPECT_THROW(EnvDirectory(kName), EnvironmentError) << bad;
  }
}

}  // namespace
}  // namespace rt
