#include "app/common/output_writer.h"

#include <dirent.h>
#include <fcntl.h>
#include <openssl/evp.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <span>

namespace rt {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr size_t kBufferBytes = 1 << 20;

std::string Errno() { return std::strerror(errno); }

[[noreturn]] void Fail(const std::string& what, const fs::path& file, const std::string& why) {
  throw std::runtime_error(what + " " + file.string() + ": " + why);
}

std::string Hex(const unsigned char* bytes, size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  out.reserve(2 * n);
  for (size_t i = 0; i < n; ++i) {
    out += digits[bytes[i] >> 4];
    out += digits[bytes[i] & 15];
  }
  return out;
}

EVP_MD_CTX* Sha(void* p) { return static_cast<EVP_MD_CTX*>(p); }

/// SHA-256 and size of an open file, read to its end; false on a read error.
bool DigestOfDescriptor(int fd, uint64_t& size, std::string& sha256) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  if (!ctx) return false;
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  std::vector<char> buffer(kBufferBytes);
  size = 0;
  bool ok = true;
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) ok = false;
    if (n <= 0) break;
    EVP_DigestUpdate(ctx, buffer.data(), static_cast<size_t>(n));
    size += static_cast<uint64_t>(n);
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  sha256 = Hex(md, len);
  return ok;
}

/// SHA-256 and size of a file on disk; false when it cannot be read.
bool DigestOf(const fs::path& path, uint64_t& size, std::string& sha256) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = DigestOfDescriptor(fd, size, sha256);
  const int saved = errno;
  ::close(fd);
  errno = saved;
  return ok;
}

/// A file opened read-only in the directory `dir_fd` only if `name` is a regular file there:
/// never a symbolic link (O_NOFOLLOW), never blocking on a FIFO or a device (O_NONBLOCK, then
/// fstat). Returns the descriptor, or -1 with `why` set.
int OpenRegularIn(int dir_fd, const std::string& name, std::string& why) {
  const int fd = ::openat(dir_fd, name.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int error = errno;
    why = error == ELOOP ? "is a symbolic link (not followed)"
                         : std::string("cannot be opened: ") + std::strerror(error);
    errno = error;
    return -1;
  }
  struct stat st = {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    why = S_ISDIR(st.st_mode)    ? "is a directory, not a file"
          : S_ISFIFO(st.st_mode) ? "is a FIFO, not a file"
                                 : "is not a regular file";
    ::close(fd);
    errno = EINVAL;
    return -1;
  }
  return fd;
}

/// The whole of an open regular file, at most `max_bytes`; false when larger or unreadable.
bool ReadAll(int fd, size_t max_bytes, std::string& text) {
  text.clear();
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    if (n == 0) return true;
    if (text.size() + static_cast<size_t>(n) > max_bytes) return false;
    text.append(buffer, static_cast<size_t>(n));
  }
}

/// A plain file name inside a directory: not empty, no `/`, not `.` or `..`, no NUL.
bool PlainFileName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." &&
         name.find_first_of(std::string("/\0", 2)) == std::string::npos;
}

/// The process is gone: its temporaries are nobody's.
bool ProcessGone(long pid) {
  if (pid <= 0 || pid > std::numeric_limits<pid_t>::max()) return true;
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

/// `.NAME.tmp-PID-COUNTER` + `suffix` next to `final_path`: unique to the process and the call.
fs::path TemporaryName(const fs::path& final_path, const std::string& suffix) {
  static std::atomic<uint64_t> counter{0};
  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "." + std::string at -O2
  std::string name = ".";
  name += final_path.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  name += "-";
  name += std::to_string(counter.fetch_add(1));
  name += suffix;
  return final_path.parent_path() / name;
}

}  // namespace

AtomicFile::AtomicFile(fs::path final_path) : final_(std::move(final_path)) {
  temp_ = TemporaryName(final_, "");
  on_signal_.emplace(temp_.c_str());
  fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const std::string why = Errno();
    on_signal_->Release();
    Fail("cannot create", final_, why + " (temporary " + temp_.string() + ")");
  }
  on_signal_->Created();
  sha_ = EVP_MD_CTX_new();
  if (!sha_ || EVP_DigestInit_ex(Sha(sha_), EVP_sha256(), nullptr) != 1) {
    Abandon();
    Fail("cannot hash", final_, "OpenSSL SHA-256 unavailable");
  }
  buffer_.reserve(kBufferBytes);
}

AtomicFile::~AtomicFile() {
  Abandon();
  if (sha_) EVP_MD_CTX_free(Sha(sha_));
}

void AtomicFile::Abandon() noexcept {
  if (committed_) return;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  if (on_signal_) on_signal_->Release();
  buffer_.clear();
}

void AtomicFile::Flush() {
  size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n == 0 ? "no progress" : Errno();
      Abandon();
      Fail("cannot write", final_, why);
    }
    done += static_cast<size_t>(n);
  }
  buffer_.clear();
}

void AtomicFile::Write(std::string_view bytes) {
  if (fd_ < 0 || synced_) throw std::runtime_error("cannot write " + final_.string() + ": closed");
  EVP_DigestUpdate(Sha(sha_), bytes.data(), bytes.size());
  size_ += bytes.size();
  if (buffer_.size() + bytes.size() > kBufferBytes) Flush();
  if (bytes.size() >= kBufferBytes) {
    buffer_.assign(bytes);
    Flush();
  } else {
    buffer_.append(bytes);
  }
}

void AtomicFile::Sync() {
  if (synced_) return;
  if (fd_ < 0) throw std::runtime_error("cannot write " + final_.string() + ": closed");
  Flush();
  if (::fsync(fd_) != 0) {
    const std::string why = Errno();
    Abandon();
    Fail("cannot write", final_, why);
  }
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const std::string why = Errno();
    Abandon();
    Fail("cannot write", final_, why);
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(Sha(sha_), md, &len);
  digest_ = Hex(md, len);
  synced_ = true;
}

FileDigest AtomicFile::Commit() {
  Sync();
  if (!committed_) {
    if (::rename(temp_.c_str(), final_.c_str()) != 0) {
      const std::string why = Errno();
      Abandon();
      Fail("cannot rename into place", final_, why);
    }
    committed_ = true;
    on_signal_->Release();
    SyncDirectory(final_.parent_path());
  }
  return FileDigest{final_.filename().string(), size_, digest_};
}

AtomicPath::AtomicPath(fs::path final_path) : final_(std::move(final_path)) {
  // what an earlier writer of this name killed by SIGKILL left next to it
  RemoveStaleTemporaries(final_.parent_path().empty() ? fs::path(".") : final_.parent_path(),
                         "." + final_.filename().string() + ".tmp-");
  temp_ = TemporaryName(final_, final_.extension().string());
  on_signal_.emplace(temp_.c_str());
  const int fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    const std::string why = Errno();
    on_signal_->Release();
    Fail("cannot create", final_, why + " (temporary " + temp_.string() + ")");
  }
  on_signal_->Created();
  ::close(fd);
}

AtomicPath::~AtomicPath() { Abandon(); }

void AtomicPath::Abandon() noexcept {
  if (committed_ || temp_.empty()) return;
  ::unlink(temp_.c_str());
  if (on_signal_) on_signal_->Release();
}

void AtomicPath::Sync() {
  if (synced_ || committed_) return;
  const int fd = ::open(temp_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const std::string why = Errno() + " (temporary " + temp_.string() + ")";
    Abandon();
    Fail("cannot write", final_, why);
  }
  const bool synced = ::fsync(fd) == 0;
  const std::string why = synced ? "" : Errno();
  ::close(fd);
  if (!synced) {
    Abandon();
    Fail("cannot write", final_, why);
  }
  synced_ = true;
}

void AtomicPath::Commit() {
  if (committed_) return;
  Sync();
  if (::rename(temp_.c_str(), final_.c_str()) != 0) {
    const std::string error = Errno();
    Abandon();
    Fail("cannot rename into place", final_, error);
  }
  committed_ = true;
  on_signal_->Release();
  SyncDirectory(final_.parent_path());
}

FileDigest WriteFileAtomically(const fs::path& path, std::string_view bytes) {
  AtomicFile file(path);
  file.Write(bytes);
  return file.Commit();
}

FileDigest DigestFile(const fs::path& path) {
  FileDigest d;
  d.name = path.filename().string();
  if (!DigestOf(path, d.size, d.sha256)) Fail("cannot read", path, Errno());
  return d;
}

void SyncDirectory(const fs::path& dir) {
  const fs::path d = dir.empty() ? fs::path(".") : dir;
  const int fd = ::open(d.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) Fail("cannot open the directory", d, Errno());
  const bool ok = ::fsync(fd) == 0;
  const std::string why = ok ? "" : Errno();
  ::close(fd);
  if (!ok) Fail("cannot sync the directory", d, why);
}

DirectoryLock::DirectoryLock(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) Fail("cannot create the output directory", dir, ec.message());
  const fs::path lock = dir / kLockName;
  // never through a symbolic link (it would truncate and overwrite its target), never blocking
  // on a FIFO
  fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
  if (fd_ < 0 && errno == ELOOP)
    throw OutputLockedError(lock.string() +
                            " is a symbolic link, not a lock file: refusing to follow it (remove "
                            "it, or choose another directory)");
  if (fd_ < 0 && errno == EISDIR)
    throw OutputLockedError(lock.string() +
                            " is a directory, not a lock file: remove it, or choose another "
                            "directory");
  if (fd_ < 0) Fail("cannot create the lock file", lock, Errno());
  struct stat st = {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw OutputLockedError(lock.string() +
                            " is not a regular file: refusing to use it as the lock (remove it, "
                            "or choose another directory)");
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    char text[32] = {};
    const ssize_t n = ::pread(fd_, text, sizeof text - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (error != EWOULDBLOCK) Fail("cannot lock", lock, std::strerror(error));
    std::string holder = n > 0 ? std::string(text, static_cast<size_t>(n)) : "";
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    throw OutputLockedError(dir.string() +
                            " is being written by another regiontrack process (pid " +
                            (holder.empty() ? std::string("unknown") : holder) + ", lock " +
                            lock.string() + "): wait for it or choose another directory");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const std::string why = Errno();
    ::close(fd_);
    fd_ = -1;
    Fail("cannot write the lock file", lock, why);
  }
  RemoveStaleTemporaries(dir);  // no live writer of this directory but this one
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock; the file stays (harmless, reused)
}

std::string NewRunId() {
  unsigned char bytes[16] = {};
  size_t done = 0;
  while (done < sizeof bytes) {
    const ssize_t n = ::getrandom(bytes + done, sizeof bytes - done, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw std::runtime_error("cannot draw a run id: getrandom: " + Errno());
    done += static_cast<size_t>(n);
  }
  return Hex(bytes, sizeof bytes);
}

void WriteManifest(const fs::path& dir, const std::string& run_id,
                   const std::vector<FileDigest>& files) {
  Json j;
  j["regiontrack_manifest"] = 1;
  j["run_id"] = run_id;
  Json list = Json::array();
  for (const FileDigest& f : files)
    list.push_back(Json{{"name", f.name}, {"size", f.size}, {"sha256", f.sha256}});
  j["files"] = list;
  WriteFileAtomically(dir / kManifestName, j.dump(2) + "\n");
}

std::optional<long> TemporaryOwner(const std::string& name) {
  // .NAME.tmp-PID-COUNTER[.EXT]
  if (name.size() < 2 || name[0] != '.') return std::nullopt;
  const size_t tag = name.rfind(".tmp-");
  if (tag == std::string::npos || tag == 0) return std::nullopt;
  size_t at = tag + 5;
  auto digits = [&](long& value) {
    const size_t start = at;
    value = 0;
    while (at < name.size() && name[at] >= '0' && name[at] <= '9' && at - start < 18)
      value = value * 10 + (name[at++] - '0');
    return at > start;
  };
  long pid = 0, counter = 0;
  if (!digits(pid) || at >= name.size() || name[at++] != '-' || !digits(counter))
    return std::nullopt;
  if (at != name.size() && name[at] != '.') return std::nullopt;
  return pid;
}

std::vector<std::string> RemoveStaleTemporaries(const fs::path& dir, const std::string& prefix) {
  std::vector<std::string> removed;
  DIR* d = ::opendir(dir.c_str());
  if (!d) return removed;
  const int dir_fd = ::dirfd(d);
  while (const dirent* entry = ::readdir(d)) {
    const std::string name = entry->d_name;
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::optional<long> owner = TemporaryOwner(name);
    if (!owner || *owner == ::getpid() || !ProcessGone(*owner)) continue;
    struct stat st;
    if (::fstatat(dir_fd, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0 || !S_ISREG(st.st_mode))
      continue;
    if (::unlinkat(dir_fd, name.c_str(), 0) == 0) removed.push_back(name);
  }
  ::closedir(d);
  std::sort(removed.begin(), removed.end());
  return removed;
}

namespace {

/// `dir` holds a file named `name`, or its manifest lists one (the file may have been removed).
bool HoldsOrLists(const fs::path& dir, const char* name) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir / name, ec))) return true;
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0) return false;
  bool listed = false;
  std::string why, text;
  const int fd = OpenRegularIn(dir_fd, kManifestName, why);
  if (fd >= 0) {
    if (ReadAll(fd, size_t{64} << 20, text)) {
      const Json manifest = Json::parse(text, nullptr, false);
      if (manifest.is_object() && manifest.contains("files") && manifest["files"].is_array())
        for (const Json& f : manifest["files"])
          if (f.is_object() && f.value("name", Json()) == name) listed = true;
    }
    ::close(fd);
  }
  ::close(dir_fd);
  return listed;
}

}  // namespace

void RefuseStudyDirectory(const fs::path& dir, const std::string& what) {
  if (HoldsOrLists(dir, kStudyJournalName))
    throw OutputDirectoryError(what + ": " + dir.string() + " holds a study (" + kStudyJournalName +
                               "): refusing to write a run into it; choose another directory");
}

void RefuseRunDirectory(const fs::path& dir, const std::string& what) {
  if (HoldsOrLists(dir, kStudyJournalName)) return;
  for (const char* name : {"timeseries.csv", "scene.resolved.yaml"})
    if (HoldsOrLists(dir, name))
      throw OutputDirectoryError(what + ": " + dir.string() + " holds a run (" + name +
                                 "): refusing to write a study into it; choose another "
                                 "directory");
}

namespace {

/// The files every run directory holds (robots.csv is optional, region.csv is 2D only), and
/// those of every study directory (app/study/batch.h).
const char* const kRunRequired[] = {"timeseries.csv", "scene.resolved.yaml", "summary.json"};
const char* const kStudyRequired[] = {"runs.csv", "summary.json", "timing.csv", kStudyJournalName};
constexpr size_t kMaxManifestBytes = size_t{64} << 20;

}  // namespace

RunDirectoryCheck CheckRunDirectory(const fs::path& dir, const StudyJournalCheck& journal_check) {
  RunDirectoryCheck out;
  auto problem = [&](RunDirectoryState state, const std::string& text) {
    if (state == RunDirectoryState::kMixed || out.state == RunDirectoryState::kOk)
      out.state = state;
    out.problems.push_back(text);
  };
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0) {
    problem(RunDirectoryState::kPartial, dir.string() + " is not a directory");
    return out;
  }
  struct DirCloser {
    int fd;
    ~DirCloser() { ::close(fd); }
  } closer{dir_fd};

  // temporaries: a writer that is still writing, or one that was killed
  std::vector<std::string> names;
  {
    const int copy = ::dup(dir_fd);
    DIR* d = copy >= 0 ? ::fdopendir(copy) : nullptr;
    if (!d && copy >= 0) ::close(copy);
    if (d) {
      while (const dirent* entry = ::readdir(d)) names.push_back(entry->d_name);
      ::closedir(d);
    }
    std::sort(names.begin(), names.end());
  }
  for (const std::string& name : names)
    if (const std::optional<long> owner = TemporaryOwner(name))
      problem(RunDirectoryState::kPartial,
              (dir / name).string() + " is a temporary of an unfinished write (process " +
                  std::to_string(*owner) +
                  (ProcessGone(*owner) ? ", no longer running" : ", still running") + ")");

  const fs::path manifest_path = dir / kManifestName;
  std::string why, text;
  const int manifest_fd = OpenRegularIn(dir_fd, kManifestName, why);
  if (manifest_fd < 0) {
    struct stat st;
    const bool missing = ::fstatat(dir_fd, kManifestName, &st, AT_SYMLINK_NOFOLLOW) != 0;
    problem(RunDirectoryState::kPartial,
            missing
                ? manifest_path.string() + " is missing: the run never finished writing its outputs"
                : manifest_path.string() + " " + why + ": not a run directory's manifest");
    return out;
  }
  const bool read = ReadAll(manifest_fd, kMaxManifestBytes, text);
  ::close(manifest_fd);
  if (!read) {
    problem(RunDirectoryState::kPartial,
            manifest_path.string() + " cannot be read, or is larger than " +
                std::to_string(kMaxManifestBytes >> 20) + " MiB: not a regiontrack manifest");
    return out;
  }
  Json manifest;
  try {
    manifest = Json::parse(text);
    out.run_id = manifest.at("run_id").get<std::string>();
    manifest.at("files").get<std::vector<Json>>();
  } catch (const Json::exception& e) {
    problem(RunDirectoryState::kPartial,
            manifest_path.string() + " is not a regiontrack manifest: " + e.what());
    return out;
  }
  std::set<std::string> listed = {kManifestName};
  std::optional<Json> summary;
  for (const Json& f : manifest.at("files")) {
    std::string name, sha256;
    uint64_t size = 0;
    try {
      name = f.at("name").get<std::string>();
      size = f.at("size").get<uint64_t>();
      sha256 = f.at("sha256").get<std::string>();
    } catch (const Json::exception& e) {
      problem(RunDirectoryState::kPartial, manifest_path.string() + ": bad entry: " + e.what());
      continue;
    }
    if (!PlainFileName(name) || name == kManifestName || name == kLockName ||
        TemporaryOwner(name)) {
      problem(RunDirectoryState::kMixed, manifest_path.string() + " lists '" + name +
                                             "', which is not a file name of a run directory "
                                             "(not opened)");
      continue;
    }
    if (!listed.insert(name).second) {
      problem(RunDirectoryState::kMixed,
              manifest_path.string() + " lists " + name + " more than once");
      continue;
    }
    const fs::path path = dir / name;
    const int fd = OpenRegularIn(dir_fd, name, why);
    if (fd < 0) {
      const bool missing = errno == ENOENT;
      problem(missing ? RunDirectoryState::kPartial : RunDirectoryState::kMixed,
              path.string() + (missing ? " is missing (listed in the manifest)" : " " + why));
      continue;
    }
    uint64_t actual_size = 0;
    std::string actual_sha;
    const bool digested = DigestOfDescriptor(fd, actual_size, actual_sha);
    if (digested && name == "summary.json" && actual_size == size && actual_sha == sha256 &&
        actual_size <= kMaxManifestBytes && ::lseek(fd, 0, SEEK_SET) == 0 &&
        ReadAll(fd, kMaxManifestBytes, text)) {
      const Json parsed = Json::parse(text, nullptr, false);
      if (parsed.is_discarded() || !parsed.is_object())
        problem(RunDirectoryState::kMixed, path.string() + " is not a JSON object");
      else
        summary = parsed;
    }
    ::close(fd);
    if (!digested) {
      problem(RunDirectoryState::kPartial, path.string() + " cannot be read: " + Errno());
      continue;
    }
    if (actual_size != size || actual_sha != sha256) {
      problem(RunDirectoryState::kMixed, path.string() + " is not the file of run " + out.run_id +
                                             " (size " + std::to_string(actual_size) +
                                             ", manifest " + std::to_string(size) +
                                             (actual_sha != sha256 ? ", different SHA-256)" : ")"));
      continue;
    }
  }
  // the files every run (or study) writes: a manifest that leaves one out is not a whole run
  const bool study = listed.count(kStudyJournalName) > 0;
  std::vector<std::string> required;
  for (const char* name : study ? std::span<const char* const>(kStudyRequired)
                                : std::span<const char* const>(kRunRequired))
    required.push_back(name);
  if (!study && summary && summary->value("dim", 0) == 2) required.push_back("region.csv");
  for (const std::string& name : required)
    if (!listed.count(name))
      problem(RunDirectoryState::kPartial, manifest_path.string() + " does not list " + name +
                                               ", which every " + (study ? "study" : "run") +
                                               " writes");
  if (summary) {
    // a run's summary carries its id (a study's summary stays reproducible, without one)
    const Json id = summary->value("run_id", Json());
    if (!study && !id.is_string())
      problem(RunDirectoryState::kMixed, (dir / "summary.json").string() + " has no run_id");
    else if (id.is_string() && id.get<std::string>() != out.run_id)
      problem(RunDirectoryState::kMixed, (dir / "summary.json").string() + " belongs to run " +
                                             id.get<std::string>() + ", the manifest to run " +
                                             out.run_id);
  }
  if (study && journal_check)
    for (const std::string& p : journal_check(dir / kStudyJournalName))
      problem(RunDirectoryState::kMixed, p);
  // output files that are not part of this run (left by an earlier one)
  for (const std::string& name : names) {
    if (name.empty() || name[0] == '.' || listed.count(name)) continue;
    struct stat st;
    if (::fstatat(dir_fd, name.c_str(), &st, 0) != 0 || !S_ISREG(st.st_mode)) continue;
    problem(RunDirectoryState::kMixed,
            (dir / name).string() + " is not part of run " + out.run_id + " (an earlier run's?)");
  }
  return out;
}

}  // namespace rt
