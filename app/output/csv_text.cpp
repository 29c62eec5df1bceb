#include "app/output/csv_text.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace rt {

char* WriteDouble(char* out, double value) {
  // fmt writes the shortest digits fixed when their decimal exponent E is in [-4, 16), that is
  // when 1e-4 <= |value| < 1e16 (both bounds are doubles: a double below either has shortest
  // digits below it, since the bound itself reads back as the bound), and 0 fixed; exponent
  // notation otherwise, with the sign and at least two digits (printf's %e, as std::to_chars).
  // std::to_chars with a format and no precision writes the shortest round-trip text in that
  // format: fixed, the same digits as the shortest scientific text, the decimal point moved.
  const double magnitude = std::fabs(value);
  const std::chars_format format = (magnitude >= 1e-4 && magnitude < 1e16) || value == 0.0
                                       ? std::chars_format::fixed
                                       : std::chars_format::scientific;
  const std::to_chars_result r = std::to_chars(out, out + kMaxDoubleChars, value, format);
  if (r.ec != std::errc()) throw std::logic_error("WriteDouble: std::to_chars failed");
  return r.ptr;
}

void CsvBuffer::Append(long long value) {
  constexpr size_t kMaxChars = 24;       // -9223372036854775808: 20 chars
  char* const out = Reserve(kMaxChars);  // before reading limit_: Reserve may move it
  end_ = std::to_chars(out, out + kMaxChars, value).ptr;
}

void CsvBuffer::Append(unsigned long long value) {
  constexpr size_t kMaxChars = 24;       // 18446744073709551615: 20 chars
  char* const out = Reserve(kMaxChars);  // before reading limit_: Reserve may move it
  end_ = std::to_chars(out, out + kMaxChars, value).ptr;
}

void CsvBuffer::Append(std::string_view text) {
  if (text.empty()) return;
  std::memcpy(Reserve(text.size()), text.data(), text.size());
  end_ += text.size();
}

void CsvBuffer::Grow(size_t n) {
  const size_t size = this->size();
  const size_t capacity = static_cast<size_t>(limit_ - data_.get());
  size_t wanted = capacity > 0 ? 2 * capacity : 4096;
  while (wanted - size < n) wanted *= 2;
  std::unique_ptr<char[]> grown(new char[wanted]);
  if (size > 0) std::memcpy(grown.get(), data_.get(), size);
  data_ = std::move(grown);
  end_ = data_.get() + size;
  limit_ = data_.get() + wanted;
}

}  // namespace rt
