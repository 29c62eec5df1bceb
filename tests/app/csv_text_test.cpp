// The CSV number text (app/output/csv_text.h) is byte for byte what fmt's `{}` printed before:
// fmt stays here as the reference, over edge values, every binade, random bit patterns and
// decimals that round at their last digit.
#include "app/output/csv_text.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace rt {
namespace {

std::string Old(double value) { return fmt::format("{}", value); }

std::string New(double value) {
  char text[kMaxDoubleChars];
  return std::string(text, WriteDouble(text, value));
}

double FromBits(uint64_t bits) {
  double value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

/// Counts the values whose text differs and reports the first few.
class Comparison {
 public:
  void Check(double value) {
    ++checked_;
    const std::string expected = Old(value), actual = New(value);
    if (expected == actual) return;
    if (++mismatches_ <= 10)
      ADD_FAILURE() << "value " << fmt::format("{:a}", value) << ": fmt " << expected
                    << ", csv_text " << actual;
  }
  /// The value and its neighbours one and two ulps away on both sides.
  void CheckWithNeighbours(double value) {
    Check(value);
    double up = value, down = value;
    for (int k = 0; k < 2; ++k) {
      up = std::nextafter(up, std::numeric_limits<double>::infinity());
      down = std::nextafter(down, -std::numeric_limits<double>::infinity());
      Check(up);
      Check(down);
    }
  }
  long checked() const { return checked_; }
  long mismatches() const { return mismatches_; }

 private:
  long checked_ = 0, mismatches_ = 0;
};

TEST(CsvText, EdgeValuesAsFmtPrintsThem) {
  using limits = std::numeric_limits<double>;
  const std::vector<std::pair<double, std::string>> cases = {
      {0.0, "0"},
      {-0.0, "-0"},
      {1.0, "1"},
      {-1.0, "-1"},
      {100.0, "100"},
      {0.1, "0.1"},
      {0.1 + 0.2, "0.30000000000000004"},
      {12.5, "12.5"},
      {1e-4, "0.0001"},
      {-1.5e-4, "-0.00015"},
      {1e-5, "1e-05"},
      {1e15, "1000000000000000"},
      {1234567890123456.0, "1234567890123456"},
      {1e16, "1e+16"},
      {1.5e16, "1.5e+16"},
      {1e-300, "1e-300"},
      {1e300, "1e+300"},
      {limits::max(), "1.7976931348623157e+308"},
      {limits::lowest(), "-1.7976931348623157e+308"},
      {limits::min(), "2.2250738585072014e-308"},
      {limits::denorm_min(), "5e-324"},
      {-limits::denorm_min(), "-5e-324"},
      {limits::infinity(), "inf"},
      {-limits::infinity(), "-inf"},
      {limits::quiet_NaN(), "nan"},
      {-limits::quiet_NaN(), "-nan"},
  };
  for (const auto& [value, text] : cases) {
    EXPECT_EQ(Old(value), text) << "the reference itself";  // pins the format being matched
    EXPECT_EQ(New(value), text);
  }
  Comparison c;
  for (const auto& [value, text] : cases) c.CheckWithNeighbours(value);
  EXPECT_EQ(c.mismatches(), 0);
}

TEST(CsvText, IntegersPowersOfTenAndEveryBinade) {
  Comparison c;
  for (int i = -100000; i <= 100000; ++i) c.Check(static_cast<double>(i));
  for (int e = -325; e <= 308; ++e) c.CheckWithNeighbours(std::pow(10.0, e));
  for (int e = -1074; e <= 1023; ++e) c.CheckWithNeighbours(std::ldexp(1.0, e));
  // the fixed / exponent switches at 1e-4 and 1e16, and the first and last subnormals
  for (double v : {1e-4, 1e16, 9.999999999999999e-5, 9999999999999998.0, 0x1p-1022, 0x1p-1074,
                   0x0.fffffffffffffp-1022})
    for (double sign : {1.0, -1.0}) {
      double x = sign * v;
      for (int k = 0; k < 1000; ++k) x = std::nextafter(x, 0.0);
      for (int k = 0; k < 2000; ++k, x = std::nextafter(x, sign * 1e308)) c.Check(x);
    }
  EXPECT_EQ(c.mismatches(), 0) << "of " << c.checked();
}

TEST(CsvText, RandomBitPatterns) {
  std::mt19937_64 rng(20261215);
  Comparison c;
  for (int k = 0; k < 2000000; ++k) c.Check(FromBits(rng()));  // NaN payloads included
  // subnormals and the lowest binades above them
  for (int k = 0; k < 200000; ++k) c.Check(FromBits(rng() & ((uint64_t{1} << 54) - 1)));
  EXPECT_EQ(c.mismatches(), 0) << "of " << c.checked();
}

TEST(CsvText, RandomBitPatternsInTheFixedRange) {
  // every binade from 2^-14 (below 1e-4) to 2^54 (above 1e16), random significands and signs:
  // where the text is fixed (0.000ddd, dd.ddd, ddd000) and where it switches to exponents
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<uint64_t> biased_exponent(1023 - 14, 1023 + 54);
  Comparison c;
  for (int k = 0; k < 2000000; ++k) {
    const uint64_t sign_and_significand = rng() & (((uint64_t{1} << 52) - 1) | (uint64_t{1} << 63));
    c.Check(FromBits(sign_and_significand | (biased_exponent(rng) << 52)));
  }
  EXPECT_EQ(c.mismatches(), 0) << "of " << c.checked();
}

TEST(CsvText, RandomValuesOfARun) {
  // positions, velocities, forces and gains: uniform in ranges, every sign
  std::mt19937_64 rng(7);
  Comparison c;
  for (double range : {1e-6, 1e-3, 0.5, 1.0, 60.0, 1e4, 1e9, 1e17}) {
    std::uniform_real_distribution<double> uniform(-range, range);
    for (int k = 0; k < 100000; ++k) c.Check(uniform(rng));
  }
  EXPECT_EQ(c.mismatches(), 0) << "of " << c.checked();
}

TEST(CsvText, DecimalsThatRoundAtTheLastDigit) {
  // d.ddd...5 x 10^e with 15 to 17 significant digits: the shortest text is decided at the
  // last digit, where a tie or an off-by-one in rounding would show
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> exponent(-320, 300);
  Comparison c;
  for (int digits = 15; digits <= 17; ++digits) {
    std::uniform_int_distribution<uint64_t> mantissa(
        static_cast<uint64_t>(std::pow(10.0, digits - 1)),
        static_cast<uint64_t>(std::pow(10.0, digits)) - 1);
    for (int k = 0; k < 100000; ++k) {
      uint64_t m = mantissa(rng);
      m = m - m % 10 + 5;  // ends in 5
      const std::string text = fmt::format("{}e{}", m, exponent(rng));
      c.CheckWithNeighbours(std::strtod(text.c_str(), nullptr));
    }
  }
  EXPECT_EQ(c.mismatches(), 0) << "of " << c.checked();
}

TEST(CsvText, BufferRowsEqualFmtRows) {
  // a robots.csv-like row, many times over: the buffer grows from empty past several
  // capacities and holds exactly what fmt::format_to appended
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 10.0);
  CsvBuffer buffer;
  std::string expected;
  for (int row = 0; row < 20000; ++row) {
    const double t = 0.001 * row, a = normal(rng), b = normal(rng);
    const long k = row - 10000;
    const size_t column = static_cast<size_t>(row);
    fmt::format_to(std::back_inserter(expected), "{},{},{},{},{},{}\n", t, row, a, b, k, column);
    buffer.Append(t);
    buffer.Append(',');
    buffer.Append(row);
    buffer.Append(',');
    buffer.Append(a);
    buffer.Append(",");
    buffer.Append(b);
    buffer.Append(',');
    buffer.Append(k);
    buffer.Append(',');
    buffer.Append(column);
    buffer.Append(std::string_view("\n"));
  }
  EXPECT_EQ(buffer.view(), expected);
  EXPECT_EQ(buffer.size(), expected.size());
  // clear() keeps the storage: the next rows start at the beginning
  buffer.clear();
  EXPECT_EQ(buffer.size(), 0u);
  buffer.Append(std::string_view(""));
  buffer.Append(-0.0);
  buffer.Append(',');
  buffer.Append(std::numeric_limits<long long>::min());
  buffer.Append(',');
  buffer.Append(std::numeric_limits<unsigned long long>::max());
  buffer.Append(',');
  buffer.Append(std::numeric_limits<int>::min());
  EXPECT_EQ(buffer.view(), fmt::format("{},{},{},{}", -0.0, std::numeric_limits<long long>::min(),
                                       std::numeric_limits<unsigned long long>::max(),
                                       std::numeric_limits<int>::min()));
}

}  // namespace
}  // namespace rt
