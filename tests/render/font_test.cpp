#include "render/font.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace rt {
namespace {

int PixelsOf(char c) {
  int count = 0;
  for (int row = 0; row < kGlyphHeight; ++row)
    for (int bit = 0; bit < 8; ++bit) count += (GlyphRow(c, row) >> bit) & 1;
  return count;
}

TEST(Font, EveryPrintableGlyphButSpaceHasPixels) {
  EXPECT_EQ(PixelsOf(' '), 0);
  for (char c = '!'; c <= '~'; ++c) EXPECT_GT(PixelsOf(c), 0) << c;
}

TEST(Font, GlyphsStayInsideTheirCell) {
  for (char c = ' '; c <= '~'; ++c)
    for (int row = 0; row < kGlyphHeight; ++row)
      EXPECT_EQ(GlyphRow(c, row) & ~((1 << kGlyphWidth) - 1), 0) << c << " row " << row;
  EXPECT_EQ(GlyphRow('A', -1), 0);
  EXPECT_EQ(GlyphRow('A', kGlyphHeight), 0);
}

TEST(Font, DescendersOnlyWhereExpected) {
  for (char c : std::string("gjpqy,_|")) EXPECT_NE(GlyphRow(c, 7) | GlyphRow(c, 8), 0) << c;
  for (char c : std::string("AaXx0.")) EXPECT_EQ(GlyphRow(c, 7) | GlyphRow(c, 8), 0) << c;
}

TEST(Font, DistinctGlyphs) {
  // no two glyphs share a bitmap (catches a copy-paste slip in the table)
  for (char a = '!'; a <= '~'; ++a)
    for (char b = static_cast<char>(a + 1); b <= '~' && b > a; ++b) {
      bool same = true;
      for (int row = 0; row < kGlyphHeight; ++row)
        same = same && GlyphRow(a, row) == GlyphRow(b, row);
      EXPECT_FALSE(same) << a << " and " << b;
    }
}

TEST(Font, UnknownCharactersAreQuestionMarks) {
  for (int row = 0; row < kGlyphHeight; ++row) {
    EXPECT_EQ(GlyphRow('\t', row), GlyphRow('?', row));
    EXPECT_EQ(GlyphRow(static_cast<char>(0xC3), row), GlyphRow('?', row));
  }
}

TEST(Font, TextSize) {
  EXPECT_EQ(TextWidth("", 2), 0);
  EXPECT_EQ(TextHeight("", 2), 0);
  EXPECT_EQ(TextWidth("A", 1), kGlyphWidth);
  EXPECT_EQ(TextWidth("AB", 1), kGlyphAdvance + kGlyphWidth);
  EXPECT_EQ(TextWidth("AB", 3), 3 * (kGlyphAdvance + kGlyphWidth));
  EXPECT_EQ(TextHeight("AB", 2), 2 * kGlyphHeight);
  EXPECT_EQ(TextWidth("ABC\nD", 1), TextWidth("ABC", 1));
  EXPECT_EQ(TextHeight("ABC\nD", 1), kGlyphLineHeight + kGlyphHeight);
}

TEST(Font, WrapsAtSpacesToFit) {
  const std::string hud = "t = 1.00 s   inside 49/49   min sep 0.2 m";
  EXPECT_EQ(WrapText(hud, 1000, 1), hud);
  // 16 characters a line at scale 1: 16 * 6 - 1 px
  const std::string wrapped = WrapText(hud, 16 * kGlyphAdvance - 1, 1);
  EXPECT_EQ(wrapped, "t = 1.00 s\ninside 49/49\nmin sep 0.2 m");
  size_t start = 0;
  while (start <= wrapped.size()) {
    const size_t end = std::min(wrapped.find('\n', start), wrapped.size());
    EXPECT_LE(TextWidth(wrapped.substr(start, end - start), 1), 16 * kGlyphAdvance - 1);
    start = end + 1;
  }
  EXPECT_EQ(WrapText(hud, 2 * (16 * kGlyphAdvance - 1), 2), wrapped);  // scales with the font
  // fields stay whole when they fit, even if a single-space break would fill lines better
  EXPECT_EQ(WrapText("t = 12.00 s   max |tau| = 3.87 N", 20 * kGlyphAdvance - 1, 1),
            "t = 12.00 s\nmax |tau| = 3.87 N");
  EXPECT_EQ(WrapText("averyveryverylongword x", 30, 1), "averyveryverylongword\nx");
  EXPECT_EQ(WrapText("one two three four", 9 * kGlyphAdvance - 1, 1), "one two\nthree\nfour");
  EXPECT_EQ(WrapText("a\nb c", 1000, 1), "a\nb c");
  EXPECT_EQ(WrapText("", 10, 1), "");
}

}  // namespace
}  // namespace rt
