#include "app/common/output_writer.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/file.h>
#include <sys/random.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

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

/// SHA-256 and size of a file on disk; false when it cannot be read.
bool DigestOf(const fs::path& path, uint64_t& size, std::string& sha256) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  std::vector<char> buffer(kBufferBytes);
  size = 0;
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const std::streamsize n = in.gcount();
    if (n > 0) {
      EVP_DigestUpdate(ctx, buffer.data(), static_cast<size_t>(n));
      size += static_cast<uint64_t>(n);
    }
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  sha256 = Hex(md, len);
  return !in.bad();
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
  fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("cannot create", final_, Errno() + " (temporary " + temp_.string() + ")");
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
    SyncDirectory(final_.parent_path());
  }
  return FileDigest{final_.filename().string(), size_, digest_};
}

AtomicPath::AtomicPath(fs::path final_path) : final_(std::move(final_path)) {
  temp_ = TemporaryName(final_, final_.extension().string());
  const int fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) Fail("cannot create", final_, Errno() + " (temporary " + temp_.string() + ")");
  ::close(fd);
}

AtomicPath::~AtomicPath() { Abandon(); }

void AtomicPath::Abandon() noexcept {
  if (committed_ || temp_.empty()) return;
  ::unlink(temp_.c_str());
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
  fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("cannot create the lock file", lock, Errno());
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

RunDirectoryCheck CheckRunDirectory(const fs::path& dir) {
  RunDirectoryCheck out;
  auto problem = [&](RunDirectoryState state, const std::string& text) {
    if (state == RunDirectoryState::kMixed || out.state == RunDirectoryState::kOk)
      out.state = state;
    out.problems.push_back(text);
  };
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    problem(RunDirectoryState::kPartial, dir.string() + " is not a directory");
    return out;
  }
  const fs::path manifest_path = dir / kManifestName;
  std::ifstream in(manifest_path, std::ios::binary);
  if (!in) {
    problem(RunDirectoryState::kPartial,
            manifest_path.string() + " is missing: the run never finished writing its outputs");
    return out;
  }
  Json manifest;
  try {
    manifest = Json::parse(in);
    out.run_id = manifest.at("run_id").get<std::string>();
    manifest.at("files").get<std::vector<Json>>();
  } catch (const Json::exception& e) {
    problem(RunDirectoryState::kPartial,
            manifest_path.string() + " is not a regiontrack manifest: " + e.what());
    return out;
  }
  std::set<std::string> listed = {kManifestName};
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
    listed.insert(name);
    const fs::path path = dir / name;
    uint64_t actual_size = 0;
    std::string actual_sha;
    if (!fs::is_regular_file(path, ec) || !DigestOf(path, actual_size, actual_sha)) {
      problem(RunDirectoryState::kPartial, path.string() + " is missing (listed in the manifest)");
      continue;
    }
    if (actual_size != size || actual_sha != sha256) {
      problem(RunDirectoryState::kMixed, path.string() + " is not the file of run " + out.run_id +
                                             " (size " + std::to_string(actual_size) +
                                             ", manifest " + std::to_string(size) +
                                             (actual_sha != sha256 ? ", different SHA-256)" : ")"));
      continue;
    }
    if (name == "summary.json") {
      try {
        std::ifstream s(path, std::ios::binary);
        const Json summary = Json::parse(s);
        // a run's summary carries its id (a study's summary stays reproducible, without one)
        const std::string id = summary.value("run_id", out.run_id);
        if (id != out.run_id)
          problem(RunDirectoryState::kMixed,
                  path.string() + " belongs to run " + id + ", the manifest to run " + out.run_id);
      } catch (const Json::exception& e) {
        problem(RunDirectoryState::kMixed, path.string() + " is not JSON: " + e.what());
      }
    }
  }
  // output files that are not part of this run (left by an earlier one)
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || name.empty() || name[0] == '.' || listed.count(name)) continue;
    problem(RunDirectoryState::kMixed,
            entry.path().string() + " is not part of run " + out.run_id + " (an earlier run's?)");
  }
  return out;
}

}  // namespace rt
