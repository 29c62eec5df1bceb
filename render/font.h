#pragma once
/// A tiny embedded bitmap font for the heads-up text: 5 x 9 pixel glyphs (7 body rows and 2
/// descender rows) for printable ASCII 32..126. No GL here: the rasteriser uploads it.
#include <cstdint>
#include <string>
#include <string_view>

namespace rt {

/// Glyph size and the cell it is laid out in, px at scale 1.
inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 9;
inline constexpr int kGlyphAdvance = 6;      ///< glyph width + 1 px gap
inline constexpr int kGlyphLineHeight = 11;  ///< glyph height + 2 px leading
inline constexpr char kFirstGlyph = 32;
inline constexpr char kLastGlyph = 126;
inline constexpr int kGlyphCount = kLastGlyph - kFirstGlyph + 1;

/// Row `row` (0 = top) of the glyph for `c`: bit 4 is the leftmost pixel. Characters outside
/// 32..126 are drawn as '?'.
uint8_t GlyphRow(char c, int row);

/// Width and height in px of a (possibly multi-line, '\n'-separated) text at integer scale.
int TextWidth(std::string_view text, int scale);
int TextHeight(std::string_view text, int scale);

/// `text` with line breaks added so that no line is wider than `max_width` px: first between
/// fields (runs of two or more spaces, as in "t = 1 s   inside 9/9"), then between words; a
/// single word wider than that stays whole. Existing '\n' are kept; spaces at a break are
/// dropped.
std::string WrapText(std::string_view text, int max_width, int scale);

}  // namespace rt
