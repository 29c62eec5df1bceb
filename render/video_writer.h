#pragma once
/// Streams rendered frames to ffmpeg, which encodes an H.264 MP4 (yuv420p, plays everywhere).
#include <cstdio>
#include <string>

#include "render/image.h"

namespace rt {

/// Runs `ffmpeg -y -f rawvideo -pix_fmt rgba -s WxH -r FPS -i - -c:v libx264 -pix_fmt yuv420p
/// path` and pipes raw RGBA frames into it.
class VideoWriter {
 public:
  /// Starts ffmpeg. Throws std::runtime_error when ffmpeg is not on PATH or cannot start, and
  /// std::invalid_argument for a bad size (yuv420p needs an even width and height) or fps.
  VideoWriter(const std::string& path, int width, int height, double fps);
  /// Closes the pipe if Close() was not called; errors are then only printed to stderr.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Appends one frame; it must be width x height. Throws std::runtime_error if ffmpeg has
  /// gone (its own message is on stderr).
  void Write(const Image& image);
  /// Finishes the file and waits for ffmpeg; throws std::runtime_error with its exit status
  /// if it failed. Idempotent.
  void Close();

  int frames() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int width_, height_;
  int frames_ = 0;
  FILE* pipe_ = nullptr;
};

/// Full path of `program` found on PATH, or "" if there is none.
std::string FindOnPath(const std::string& program);

}  // namespace rt
