// Tests for scenes/message_text: EscapeForMessage keeps printable UTF-8, escapes control
// characters and invalid UTF-8 as \xHH, is idempotent, and its output is always valid UTF-8
// without NUL.
#include "scenes/message_text.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace rt {
namespace {

using namespace std::string_literals;

/// True when `text` is valid UTF-8 (no overlong forms, surrogates or code points past U+10FFFF).
bool ValidUtf8(const std::string& text) {
  for (size_t i = 0; i < text.size();) {
    const auto lead = static_cast<uint8_t>(text[i]);
    size_t length = lead < 0x80                    ? 1
                    : lead >= 0xc2 && lead <= 0xdf ? 2
                    : lead >= 0xe0 && lead <= 0xef ? 3
                    : lead >= 0xf0 && lead <= 0xf4 ? 4
                                                   : 0;
    if (length == 0 || i + length > text.size()) return false;
    uint32_t code = length == 1 ? lead : lead & (0x7fu >> length);
    for (size_t k = 1; k < length; ++k) {
      const auto c = static_cast<uint8_t>(text[i + k]);
      if ((c & 0xc0u) != 0x80u) return false;
      code = (code << 6) | (c & 0x3fu);
    }
    const uint32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
    if (code < smallest[length] || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff))
      return false;
    i += length;
  }
  return true;
}

TEST(MessageText, KeepsPrintableUtf8) {
  EXPECT_EQ(EscapeForMessage("rock.obj: 'abc' at 1.5 m"), "rock.obj: 'abc' at 1.5 m");
  EXPECT_EQ(EscapeForMessage("Fels \xc3\xa4 \xe2\x82\xac \xf0\x9f\xaa\xa8"),
            "Fels \xc3\xa4 \xe2\x82\xac \xf0\x9f\xaa\xa8");  // a, euro sign, rock emoji
  EXPECT_EQ(EscapeForMessage("back\\slash"), "back\\slash");
}

TEST(MessageText, EscapesControlAndInvalidBytes) {
  EXPECT_EQ(EscapeForMessage("a\xff"
                             "b"),
            "a\\xffb");
  EXPECT_EQ(EscapeForMessage("a\0b"s), "a\\x00b");  // a NUL no longer ends the message
  EXPECT_EQ(EscapeForMessage("tab\there\nnew\x7f"), "tab\\x09here\\x0anew\\x7f");
  EXPECT_EQ(EscapeForMessage("\xc0\xaf"), "\\xc0\\xaf");                    // overlong '/'
  EXPECT_EQ(EscapeForMessage("\xed\xa0\x80"), "\\xed\\xa0\\x80");           // a surrogate
  EXPECT_EQ(EscapeForMessage("\xf4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80");  // past U+10FFFF
  EXPECT_EQ(EscapeForMessage("\xc2\x85"), "\\xc2\\x85");                    // C1 control NEL
  EXPECT_EQ(EscapeForMessage("cut \xe2\x82"), "cut \\xe2\\x82");            // truncated sequence
}

TEST(MessageText, EveryByteGivesValidUtf8AndEscapingTwiceChangesNothing) {
  std::string all;
  for (int b = 0; b < 256; ++b) all += static_cast<char>(b);
  for (const std::string& text : {all, all + all.substr(0, 130), "\xe2\x82\xac\xff\xe2"s}) {
    const std::string once = EscapeForMessage(text);
    EXPECT_TRUE(ValidUtf8(once)) << once;
    EXPECT_EQ(once.find('\0'), std::string::npos);
    EXPECT_EQ(EscapeForMessage(once), once);
  }
}

}  // namespace
}  // namespace rt
