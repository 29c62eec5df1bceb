#include "scenes/message_text.h"

#include <cstdint>

namespace rt {
namespace {

/// Length of the valid UTF-8 sequence of a printable character at text[i], or 0.
size_t PrintableSequence(std::string_view text, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<uint8_t>(text[k]); };
  const uint8_t lead = byte(i);
  if (lead < 0x80) return lead >= 0x20 && lead != 0x7f ? 1 : 0;
  size_t length = 0;
  uint32_t code = 0;
  if (lead >= 0xc2 && lead <= 0xdf) {
    length = 2;
    code = lead & 0x1fu;
  } else if (lead >= 0xe0 && lead <= 0xef) {
    length = 3;
    code = lead & 0x0fu;
  } else if (lead >= 0xf0 && lead <= 0xf4) {
    length = 4;
    code = lead & 0x07u;
  } else {
    return 0;  // a continuation byte, an overlong lead (0xc0, 0xc1) or beyond U+10FFFF
  }
  if (i + length > text.size()) return 0;
  for (size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xc0u) != 0x80u) return 0;
    code = (code << 6) | (byte(i + k) & 0x3fu);
  }
  const uint32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
  if (code < smallest[length] || code > 0x10ffff) return 0;  // overlong or too large
  if (code >= 0xd800 && code <= 0xdfff) return 0;            // a surrogate
  if (code >= 0x80 && code <= 0x9f) return 0;                // a C1 control character
  return length;
}

}  // namespace

std::string EscapeForMessage(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    if (const size_t length = PrintableSequence(text, i)) {
      out.append(text.substr(i, length));
      i += length;
      continue;
    }
    const auto byte = static_cast<uint8_t>(text[i]);
    out += "\\x";
    out += kHex[byte >> 4];
    out += kHex[byte & 0x0f];
    ++i;
  }
  return out;
}

}  // namespace rt
