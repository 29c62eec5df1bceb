#pragma once
/// The numbers of the run's CSV files (timeseries.csv, robots.csv, region.csv) as text, without
/// a formatting library: std::to_chars into a reused buffer.
///
/// The text is byte for byte what fmt's `{}` printed before (fmt 9, `fmt::format("{}", x)`), so
/// the files did not change: a double is its shortest round-trip decimal (the fewest digits
/// that read back to the same bits, the nearest of them to the value), written
///   - in fixed notation when its decimal exponent E (of the first digit) is in [-4, 16):
///     `0`, `-0`, `1`, `100`, `0.0001`, `12.5`, `1234567890123456`;
///   - in exponent notation otherwise, the exponent signed and at least two digits:
///     `1e-05`, `1.5e+16`, `5e-324`, `1.7976931348623157e+308`;
///   - `inf`, `-inf`, `nan`, `-nan` when not finite.
/// tests/app/csv_text_test.cpp checks this against fmt over millions of values.
#include <cstddef>
#include <memory>
#include <string_view>

namespace rt {

/// Longest text WriteDouble writes: `-1.2345678901234567e-308` (24 chars), with room to spare.
inline constexpr size_t kMaxDoubleChars = 32;

/// Writes `value` as described above at `out` (at least kMaxDoubleChars bytes); returns the end.
char* WriteDouble(char* out, double value);

/// A growing byte buffer that CSV rows are appended to and that is reused from row to row
/// (clear() keeps its capacity): no allocation once it is large enough.
class CsvBuffer {
 public:
  void Append(double value) { end_ = WriteDouble(Reserve(kMaxDoubleChars), value); }
  /// An integer (int, long, size_t), as decimal digits.
  void Append(long long value);
  void Append(unsigned long long value);
  void Append(int value) { Append(static_cast<long long>(value)); }
  void Append(long value) { Append(static_cast<long long>(value)); }
  void Append(unsigned long value) { Append(static_cast<unsigned long long>(value)); }
  void Append(char c) {
    *Reserve(1) = c;
    ++end_;
  }
  void Append(std::string_view text);

  std::string_view view() const { return {data_.get(), static_cast<size_t>(end_ - data_.get())}; }
  size_t size() const { return static_cast<size_t>(end_ - data_.get()); }
  void clear() { end_ = data_.get(); }

 private:
  /// At least `n` writable bytes at the end; returns the write position (end_).
  char* Reserve(size_t n) {
    if (static_cast<size_t>(limit_ - end_) < n) Grow(n);
    return end_;
  }
  void Grow(size_t n);
  std::unique_ptr<char[]> data_;
  char* end_ = nullptr;
  char* limit_ = nullptr;
};

}  // namespace rt
