#include "render/video_writer.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <vector>

extern char** environ;

namespace rt {
namespace {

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

uint64_t BigEndian(const unsigned char* p, int bytes) {
  uint64_t value = 0;
  for (int k = 0; k < bytes; ++k) value = (value << 8) | p[k];
  return value;
}

/// Calls `visit(type, payload, payload_size)` for each box in [data, data + size); false when a
/// box is cut off or its size is impossible.
bool ForEachBox(
    const unsigned char* data, uint64_t size,
    const std::function<void(const std::string&, const unsigned char*, uint64_t)>& visit) {
  uint64_t at = 0;
  while (at < size) {
    if (size - at < 8) return false;
    uint64_t box = BigEndian(data + at, 4), header = 8;
    const std::string type(reinterpret_cast<const char*>(data + at + 4), 4);
    if (box == 1) {
      if (size - at < 16) return false;
      box = BigEndian(data + at + 8, 8);
      header = 16;
    } else if (box == 0) {
      box = size - at;
    }
    if (box < header || box > size - at) return false;
    visit(type, data + at + header, box - header);
    at += box;
  }
  return true;
}

/// The `stsz` sample count of the first video track of a `moov` payload, or -1.
int64_t VideoSamples(const unsigned char* moov, uint64_t size) {
  int64_t found = -1;
  ForEachBox(moov, size, [&](const std::string& type, const unsigned char* trak, uint64_t n) {
    if (type != "trak" || found >= 0) return;
    bool video = false;
    int64_t samples = -1;
    ForEachBox(trak, n, [&](const std::string& t, const unsigned char* mdia, uint64_t m) {
      if (t != "mdia") return;
      ForEachBox(mdia, m, [&](const std::string& t2, const unsigned char* p, uint64_t k) {
        if (t2 == "hdlr" && k >= 12) video = std::memcmp(p + 8, "vide", 4) == 0;
        if (t2 != "minf") return;
        ForEachBox(p, k, [&](const std::string& t3, const unsigned char* stbl, uint64_t l) {
          if (t3 != "stbl") return;
          ForEachBox(stbl, l, [&](const std::string& t4, const unsigned char* stsz, uint64_t z) {
            if (t4 == "stsz" && z >= 12) samples = static_cast<int64_t>(BigEndian(stsz + 8, 4));
          });
        });
      });
    });
    if (video) found = samples;
  });
  return found;
}

/// Reads exactly `size` bytes at `offset`; false otherwise.
bool ReadAt(int fd, uint64_t offset, unsigned char* out, uint64_t size) {
  uint64_t done = 0;
  while (done < size) {
    const ssize_t n = ::pread(fd, out + done, size - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<uint64_t>(n);
  }
  return true;
}

}  // namespace

Mp4Inspection InspectMp4(const std::string& path) {
  Mp4Inspection out;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  struct stat st;
  if (fd < 0 || ::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    out.problem =
        fd < 0 ? std::string("cannot be read: ") + std::strerror(errno) : "is not a regular file";
    if (fd >= 0) ::close(fd);
    return out;
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (size == 0) {
    out.problem = "is empty";
    ::close(fd);
    return out;
  }
  std::vector<std::string> boxes;
  uint64_t at = 0, moov_at = 0, moov_size = 0;
  while (at < size && out.problem.empty()) {
    unsigned char header[16];
    if (size - at < 8 || !ReadAt(fd, at, header, 8)) {
      out.problem = "is cut off at byte " + std::to_string(at) + " (an incomplete box header)";
      break;
    }
    uint64_t box = BigEndian(header, 4), header_size = 8;
    const std::string type(reinterpret_cast<const char*>(header + 4), 4);
    if (box == 1) {
      if (size - at < 16 || !ReadAt(fd, at + 8, header + 8, 8)) {
        out.problem = "is cut off at byte " + std::to_string(at) + " (an incomplete box header)";
        break;
      }
      box = BigEndian(header + 8, 8);
      header_size = 16;
    } else if (box == 0) {
      box = size - at;
    }
    if (box < header_size || box > size - at) {
      out.problem = "is cut off: its box '" + type + "' at byte " + std::to_string(at) +
                    " claims " + std::to_string(box) + " bytes, the file ends " +
                    std::to_string(size - at) + " bytes after its start";
      break;
    }
    if (boxes.empty() && type != "ftyp") out.problem = "does not start with an MP4 'ftyp' box";
    if (type == "moov" && moov_size == 0) {
      moov_at = at + header_size;
      moov_size = box - header_size;
    }
    boxes.push_back(type);
    at += box;
  }
  auto has = [&](const char* type) {
    for (const std::string& b : boxes)
      if (b == type) return true;
    return false;
  };
  if (out.problem.empty() && !has("moov"))
    out.problem = "has no 'moov' box (the index ffmpeg writes last: the file is unfinished)";
  if (out.problem.empty() && !has("mdat")) out.problem = "has no 'mdat' box (no media data)";
  if (out.problem.empty()) {
    constexpr uint64_t kMaxMoovBytes = uint64_t{1} << 30;
    std::vector<unsigned char> moov;
    if (moov_size > kMaxMoovBytes) {
      out.problem = "has a 'moov' box larger than 1 GiB";
    } else {
      moov.resize(moov_size);
      if (!ReadAt(fd, moov_at, moov.data(), moov_size))
        out.problem = "cannot be read: " + std::string(std::strerror(errno));
      else
        out.video_frames = VideoSamples(moov.data(), moov_size);
    }
  }
  ::close(fd);
  return out;
}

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
  std::ostringstream rate, size;
  rate.precision(10);
  rate << fps;
  size << width << "x" << height;
  std::vector<std::string> args = {ffmpeg,     "-hide_banner", "-loglevel", "error",   "-y",
                                   "-f",       "rawvideo",     "-pix_fmt",  "rgba",    "-s",
                                   size.str(), "-r",           rate.str(),  "-i",      "-",
                                   "-c:v",     "libx264",      "-pix_fmt",  "yuv420p", path};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw std::runtime_error("video " + path + ": cannot start ffmpeg: " + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  const int error = posix_spawn(&pid_, ffmpeg.c_str(), &actions, &attributes, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  ::close(fds[0]);
  if (error != 0) {
    ::close(fds[1]);
    pid_ = -1;
    throw std::runtime_error("video " + path + ": cannot start ffmpeg: " + std::strerror(error));
  }
  pipe_ = fds[1];
}

VideoWriter::~VideoWriter() {
  try {
    Close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
  }
}

void VideoWriter::Write(const Image& image) {
  if (pipe_ < 0) throw std::runtime_error("video " + path_ + ": already closed");
  if (image.width != width_ || image.height != height_ ||
      image.rgba.size() != static_cast<size_t>(width_) * height_ * 4)
    throw std::invalid_argument("video " + path_ + ": frame is " + std::to_string(image.width) +
                                " x " + std::to_string(image.height) + ", expected " +
                                std::to_string(width_) + " x " + std::to_string(height_));
  bool ok = true;
  {
    SigpipeBlock block;
    const unsigned char* bytes = image.rgba.data();
    size_t done = 0;
    while (done < image.rgba.size()) {
      const ssize_t n = ::write(pipe_, bytes + done, image.rgba.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ok = false;
        break;
      }
      done += static_cast<size_t>(n);
    }
  }
  if (!ok)
    throw std::runtime_error("video " + path_ + ": ffmpeg stopped accepting frames after " +
                             std::to_string(frames_) + " (see its message above)");
  ++frames_;
}

void VideoWriter::Close() {
  if (pipe_ < 0) return;
  ::close(pipe_);  // ffmpeg sees the end of its input, writes the index and exits
  pipe_ = -1;
  int status = 0;
  pid_t waited;
  {
    SigpipeBlock block;
    while ((waited = ::waitpid(pid_, &status, 0)) < 0 && errno == EINTR) {
    }
  }
  pid_ = -1;
  if (waited < 0)
    throw std::runtime_error("video " + path_ +
                             ": waiting for ffmpeg failed: " + std::strerror(errno));
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                              : "signal " + std::to_string(WTERMSIG(status));
    throw std::runtime_error("video " + path_ + ": ffmpeg failed (" + how + ")");
  }
  // ffmpeg's status is not enough (a full disk can end with exit 0): the file itself
  const Mp4Inspection mp4 = InspectMp4(path_);
  if (!mp4.problem.empty())
    throw std::runtime_error("video " + path_ + ": ffmpeg exited 0, but the file " + mp4.problem);
  if (mp4.video_frames != frames_)
    throw std::runtime_error("video " + path_ + ": ffmpeg exited 0, but the file holds " +
                             (mp4.video_frames < 0 ? std::string("no video track")
                                                   : std::to_string(mp4.video_frames) + " frames") +
                             ", " + std::to_string(frames_) + " were written");
}

}  // namespace rt
