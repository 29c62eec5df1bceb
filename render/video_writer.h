#pragma once
/// Streams rendered frames to ffmpeg, which encodes an H.264 MP4 (yuv420p, plays everywhere).
#include <sys/types.h>

#include <cstdint>
#include <string>

#include "render/image.h"

namespace rt {

/// Runs `ffmpeg -y -f rawvideo -pix_fmt rgba -s WxH -r FPS -i - -c:v libx264 -pix_fmt yuv420p
/// path` (the ffmpeg found on PATH, started without a shell) and pipes raw RGBA frames into it.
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
  /// Finishes the file and waits for ffmpeg, then checks what it wrote: throws
  /// std::runtime_error when ffmpeg failed (its exit status), when the file is not a complete
  /// MP4 (InspectMp4: empty, truncated, no `moov`) or holds another number of frames than were
  /// written, whatever ffmpeg's status (a full disk can end in "Error writing trailer" and
  /// exit 0). Idempotent (a second call does nothing).
  void Close();

  int frames() const { return frames_; }
  const std::string& path() const { return path_; }
  /// ffmpeg's process id while it runs (before Close), else -1.
  pid_t pid() const { return pid_; }

 private:
  std::string path_;
  int width_, height_;
  int frames_ = 0;
  int pipe_ = -1;  // ffmpeg's standard input
  pid_t pid_ = -1;
};

/// What InspectMp4 found in a file.
struct Mp4Inspection {
  /// Empty when the file is a whole MP4: it starts with an `ftyp` box, its top-level boxes
  /// cover it exactly (none cut off), and it has a `moov` and an `mdat` box. Else the reason.
  std::string problem;
  /// Samples (frames) of the first video track (`trak` whose `hdlr` is `vide`: its `stsz`
  /// sample count), or -1 when the file has none.
  int64_t video_frames = -1;
};

/// Reads an MP4 file's top-level box list and its `moov` box (never the media data). Never
/// throws: an unreadable file is a problem too.
Mp4Inspection InspectMp4(const std::string& path);

/// Full path of `program` found on PATH, or "" if there is none.
std::string FindOnPath(const std::string& program);

}  // namespace rt
