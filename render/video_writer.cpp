#include "render/video_writer.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <stdexcept>

namespace rt {
namespace {

/// `text` quoted for /bin/sh.
std::string ShellQuote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

/// Blocks SIGPIPE on this thread while alive, so that a dead ffmpeg makes writes fail with
/// EPIPE instead of killing the process; a SIGPIPE raised meanwhile is consumed on the way out.
class SigpipeBlock {
 public:
  SigpipeBlock() {
    sigemptyset(&pipe_only_);
    sigaddset(&pipe_only_, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe_only_, &previous_);
  }
  ~SigpipeBlock() {
    const timespec zero{0, 0};
    while (sigtimedwait(&pipe_only_, nullptr, &zero) > 0) {
    }
    pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
  }
  SigpipeBlock(const SigpipeBlock&) = delete;
  SigpipeBlock& operator=(const SigpipeBlock&) = delete;

 private:
  sigset_t pipe_only_, previous_;
};

}  // namespace

std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    // an empty PATH entry means the current directory
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + program;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps)
    : path_(path), width_(width), height_(height) {
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0)
    throw std::invalid_argument("video " + path +
                                ": width and height must be positive and even "
                                "(H.264 yuv420p), got " +
                                std::to_string(width) + " x " + std::to_string(height));
  if (!(fps > 0.0) || !std::isfinite(fps))
    throw std::invalid_argument("video " + path + ": fps must be positive");
  const std::string ffmpeg = FindOnPath("ffmpeg");
  if (ffmpeg.empty())
    throw std::runtime_error("video " + path +
                             ": ffmpeg is not on PATH (Debian: apt-get install ffmpeg)");
  std::ostringstream command;
  command.precision(10);
  command << ShellQuote(ffmpeg) << " -hide_banner -loglevel error -y -f rawvideo -pix_fmt rgba"
          << " -s " << width << "x" << height << " -r " << fps
          << " -i - -c:v libx264 -pix_fmt yuv420p " << ShellQuote(path);
  pipe_ = popen(command.str().c_str(), "w");
  if (pipe_ == nullptr)
    throw std::runtime_error("video " + path + ": cannot start ffmpeg: " + std::strerror(errno));
}

VideoWriter::~VideoWriter() {
  try {
    Close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
  }
}

void VideoWriter::Write(const Image& image) {
  if (pipe_ == nullptr) throw std::runtime_error("video " + path_ + ": already closed");
  if (image.width != width_ || image.height != height_ ||
      image.rgba.size() != static_cast<size_t>(width_) * height_ * 4)
    throw std::invalid_argument("video " + path_ + ": frame is " + std::to_string(image.width) +
                                " x " + std::to_string(image.height) + ", expected " +
                                std::to_string(width_) + " x " + std::to_string(height_));
  bool ok;
  {
    SigpipeBlock block;
    ok = std::fwrite(image.rgba.data(), 1, image.rgba.size(), pipe_) == image.rgba.size() &&
         std::fflush(pipe_) == 0;
  }
  if (!ok)
    throw std::runtime_error("video " + path_ + ": ffmpeg stopped accepting frames after " +
                             std::to_string(frames_) + " (see its message above)");
  ++frames_;
}

void VideoWriter::Close() {
  if (pipe_ == nullptr) return;
  FILE* pipe = pipe_;
  pipe_ = nullptr;
  int status;
  {
    SigpipeBlock block;
    status = pclose(pipe);
  }
  if (status == -1)
    throw std::runtime_error("video " + path_ +
                             ": waiting for ffmpeg failed: " + std::strerror(errno));
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                              : "signal " + std::to_string(WTERMSIG(status));
    throw std::runtime_error("video " + path_ + ": ffmpeg failed (" + how + ")");
  }
}

}  // namespace rt
