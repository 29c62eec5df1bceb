#pragma once
/// PNG files of rendered images (libpng; png_writer.cpp is the only file including png.h).
#include <string>

#include "render/image.h"

namespace rt {

/// Writes an 8-bit RGBA PNG atomically: into a temporary file in the same directory, then
/// renamed over `path`, so a reader never sees half a file. Throws std::runtime_error naming
/// the path on failure.
void WritePng(const Image& image, const std::string& path);

/// Encodes an 8-bit RGBA PNG in memory (for a caller that writes files its own way, e.g.
/// through regiontrack's one output writer). Throws std::runtime_error on failure.
std::string EncodePng(const Image& image);

/// Reads a PNG of any libpng-supported format, converted to 8-bit RGBA. Throws
/// std::runtime_error naming the path on failure.
Image ReadPng(const std::string& path);

}  // namespace rt
