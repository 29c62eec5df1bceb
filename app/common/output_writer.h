#pragma once
/// The one output writer of every `regiontrack` command: run directories (`run`), study
/// directories (`batch`) and frames all write through it.
///
/// - **Atomic**: a file is written under a temporary name unique to the process and the call
///   (`.NAME.tmp-PID-COUNTER`, created with O_EXCL) in its final directory, then renamed into
///   place, so a reader never sees a half-written file under its final name.
/// - **Durable**: the file is fsynced before the rename and the directory after it.
/// - **Checked**: every write, flush, sync, close and rename is checked; the error names the
///   final file and the reason (errno text); the temporary is removed on every failure path.
/// - **Locked**: a directory being written is locked (flock on DIR/.lock, which holds the
///   writer's pid); a second writer is refused, naming the holder.
/// - **Self-describing**: DIR/manifest.json, written last, lists every file of one run with its
///   size and SHA-256 and the run id; CheckRunDirectory() says whether the set is complete and
///   from one run (ok), has files missing (partial) or changed / from another run (mixed).
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rt {

/// A directory is locked by another process (its pid in the message). Bad input: exit 2.
class OutputLockedError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Size and SHA-256 (lower-case hex) of one committed file.
struct FileDigest {
  std::string name;  ///< file name relative to its directory
  uint64_t size = 0;
  std::string sha256;
};

/// One output file, written under a unique temporary name and committed into place.
/// Destroying it uncommitted removes the temporary (an exception leaves nothing behind).
class AtomicFile {
 public:
  /// Creates the temporary next to `final_path`. Throws std::runtime_error naming the file.
  explicit AtomicFile(std::filesystem::path final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Appends bytes (buffered; every underlying write is checked). Throws std::runtime_error.
  void Write(std::string_view bytes);
  /// Flushes, fsyncs and closes the temporary: after this every byte is on disk (a full disk
  /// fails here, before any file of a set is renamed). Throws std::runtime_error.
  void Sync();
  /// Sync() if not done, renames the temporary to the final name and fsyncs the directory.
  /// Returns the file's digest. Throws std::runtime_error.
  FileDigest Commit();
  /// Removes the temporary without committing (idempotent, never throws).
  void Abandon() noexcept;

  const std::filesystem::path& final_path() const { return final_; }
  const std::filesystem::path& temp_path() const { return temp_; }

 private:
  void Flush();
  std::filesystem::path final_, temp_;
  int fd_ = -1;
  bool synced_ = false, committed_ = false;
  std::string buffer_;
  uint64_t size_ = 0;
  void* sha_ = nullptr;  // EVP_MD_CTX
  std::string digest_;
};

/// A file written by another program (ffmpeg for `--video`) under a unique temporary name,
/// committed into place like an AtomicFile. The temporary (`.NAME.tmp-PID-COUNTER.EXT`, the
/// final name's extension kept so that the program picks the same format from it) is created
/// empty with O_EXCL next to the final name; the program writes it by its path; Commit() fsyncs
/// it, renames it into place and fsyncs the directory. Destroying it uncommitted removes the
/// temporary, so a failed or stopped writer never leaves a partial file under the final name.
class AtomicPath {
 public:
  /// Reserves the temporary next to `final_path`. Throws std::runtime_error naming the file.
  explicit AtomicPath(std::filesystem::path final_path);
  ~AtomicPath();
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;

  /// fsyncs the temporary (once; a later Commit does not again). Throws std::runtime_error
  /// naming the final file (the temporary is then removed).
  void Sync();
  /// Sync() if not done, renames the temporary to the final name and fsyncs the directory.
  /// Throws std::runtime_error naming the final file (the temporary is then removed).
  void Commit();
  /// Removes the temporary without committing (idempotent, never throws).
  void Abandon() noexcept;

  const std::filesystem::path& final_path() const { return final_; }
  const std::filesystem::path& temp_path() const { return temp_; }

 private:
  std::filesystem::path final_, temp_;
  bool synced_ = false, committed_ = false;
};

/// Writes `bytes` to `path` atomically and durably. Returns its digest. Throws
/// std::runtime_error naming `path`.
FileDigest WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes);

/// Size and SHA-256 of a file in place (the journal, appended to rather than written whole).
/// Throws std::runtime_error naming it.
FileDigest DigestFile(const std::filesystem::path& path);

/// fsyncs a directory (after a rename in it). Throws std::runtime_error naming it.
void SyncDirectory(const std::filesystem::path& dir);

/// An exclusive lock on an output directory (flock on DIR/.lock), held while this lives.
class DirectoryLock {
 public:
  /// Creates `dir` if needed and locks it. Throws OutputLockedError naming the holder's pid
  /// when another process holds it, std::runtime_error on I/O errors.
  explicit DirectoryLock(const std::filesystem::path& dir);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

/// A new run id: 128 random bits (getrandom) in hex; unique per run, never reused.
std::string NewRunId();

/// The manifest of a run directory: which files belong to the run `run_id`.
inline constexpr const char* kManifestName = "manifest.json";
/// The lock file DirectoryLock holds in a directory.
inline constexpr const char* kLockName = ".lock";
/// Writes DIR/manifest.json (atomically, last of a run's files).
void WriteManifest(const std::filesystem::path& dir, const std::string& run_id,
                   const std::vector<FileDigest>& files);

enum class RunDirectoryState { kOk, kPartial, kMixed };

struct RunDirectoryCheck {
  RunDirectoryState state = RunDirectoryState::kOk;
  std::string run_id;                 ///< the manifest's, when there is one
  std::vector<std::string> problems;  ///< one line per problem, naming the file
};

/// Checks a run or study directory against its manifest: every listed file present with its
/// size and hash (else mixed, or partial when missing), summary.json's run_id the
/// manifest's, no manifest (partial: the run never finished writing).
RunDirectoryCheck CheckRunDirectory(const std::filesystem::path& dir);

}  // namespace rt
