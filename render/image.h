#pragma once
/// An 8-bit RGBA image in memory, as the renderer produces it and the PNG and video writers
/// consume it.
#include <array>
#include <cstdint>
#include <vector>

namespace rt {

/// width x height pixels, 4 bytes each (R, G, B, A), top row first.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<size_t>(w) * h * 4, 0) {}
  /// The pixel at column x, row y (0 = top); no bounds check.
  std::array<uint8_t, 4> At(int x, int y) const {
    const size_t i = (static_cast<size_t>(y) * width + x) * 4;
    return {rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]};
  }
};

}  // namespace rt
