#include "app/output/csv_text.h"

#include <charconv>
#include <cstring>
#include <stdexcept>

namespace rt {

char* WriteDouble(char* out, double value) {
  // the shortest round-trip digits in exponent notation, `-d.ddde+XX` (std::to_chars, exact):
  // that is fmt's text outside [1e-4, 1e16) and the digits to lay out fixed inside it
  char sci[kMaxDoubleChars];
  const std::to_chars_result r =
      std::to_chars(sci, sci + sizeof sci, value, std::chars_format::scientific);
  if (r.ec != std::errc()) throw std::logic_error("WriteDouble: std::to_chars failed");
  const char* p = sci;
  const char* const end = r.ptr;
  if (*p == '-') *out++ = *p++;
  const char* e = static_cast<const char*>(std::memchr(p, 'e', static_cast<size_t>(end - p)));
  if (!e) {  // inf, nan
    std::memcpy(out, p, static_cast<size_t>(end - p));
    return out + (end - p);
  }
  // E: the decimal exponent of the first digit (`e+XX`, `e-XXX`)
  int exponent = 0;
  for (const char* q = e + 2; q < end; ++q) exponent = 10 * exponent + (*q - '0');
  if (e[1] == '-') exponent = -exponent;
  if (exponent < -4 || exponent >= 16) {
    std::memcpy(out, p, static_cast<size_t>(end - p));
    return out + (end - p);
  }
  // the significant digits d1 d2 ... dn, without the point
  char digits[20];
  int n = 0;
  digits[n++] = p[0];
  for (const char* q = p + 2; q < e; ++q) digits[n++] = *q;  // p[1] is '.' when n > 1
  if (exponent < 0) {                                        // 0.000ddd
    *out++ = '0';
    *out++ = '.';
    for (int k = -1; k > exponent; --k) *out++ = '0';
    std::memcpy(out, digits, static_cast<size_t>(n));
    return out + n;
  }
  const int integer_digits = exponent + 1;
  if (n <= integer_digits) {  // ddd000
    std::memcpy(out, digits, static_cast<size_t>(n));
    out += n;
    for (int k = n; k < integer_digits; ++k) *out++ = '0';
    return out;
  }
  // dd.ddd
  std::memcpy(out, digits, static_cast<size_t>(integer_digits));
  out += integer_digits;
  *out++ = '.';
  std::memcpy(out, digits + integer_digits, static_cast<size_t>(n - integer_digits));
  return out + (n - integer_digits);
}

void CsvBuffer::Append(long long value) {
  constexpr size_t kMaxChars = 24;  // -9223372036854775808: 20 chars
  char* const out = Reserve(kMaxChars);  // before reading limit_: Reserve may move it
  end_ = std::to_chars(out, out + kMaxChars, value).ptr;
}

void CsvBuffer::Append(unsigned long long value) {
  constexpr size_t kMaxChars = 24;  // 18446744073709551615: 20 chars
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
