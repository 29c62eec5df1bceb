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
///   writer's pid, opened with O_NOFOLLOW); a second writer is refused, naming the holder.
/// - **Cleaned up**: SIGINT, SIGTERM and SIGHUP remove the process's temporaries
///   (signal_cleanup.h); what SIGKILL leaves, the next writer of the directory removes (the
///   temporaries whose pid is no longer running).
/// - **Self-describing**: DIR/manifest.json, written last, lists every file of one run with its
///   size and SHA-256 and the run id; CheckRunDirectory() says whether the set is complete and
///   from one run (ok), has files missing or temporaries left (partial) or changed / from
///   another run (mixed). A run is never written into a study directory.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "app/common/signal_cleanup.h"

namespace rt {

/// An output directory that must not be written (it holds another kind of output, or its lock
/// file is not one). Bad input: exit 2, nothing written.
class OutputDirectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A directory is locked by another process (its pid in the message), or its lock file is a
/// symbolic link or not a regular file. Bad input: exit 2.
class OutputLockedError : public OutputDirectoryError {
 public:
  using OutputDirectoryError::OutputDirectoryError;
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
  std::optional<SignalCleanupFile> on_signal_;  // removes the temporary on SIGINT/TERM/HUP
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
  std::optional<SignalCleanupFile> on_signal_;  // removes the temporary on SIGINT/TERM/HUP
};

/// Writes `bytes` to `path` atomically and durably. Returns its digest. Throws
/// std::runtime_error naming `path`.
FileDigest WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes);

/// Size and SHA-256 of a file in place (the journal, appended to rather than written whole).
/// Throws std::runtime_error naming it.
FileDigest DigestFile(const std::filesystem::path& path);

/// fsyncs a directory (after a rename in it). Throws std::runtime_error naming it.
void SyncDirectory(const std::filesystem::path& dir);

/// The process id in a temporary's name (`.NAME.tmp-PID-COUNTER[.EXT]`), or nothing when
/// `file_name` is not one of this writer's temporaries.
std::optional<long> TemporaryOwner(const std::string& file_name);

/// Removes the temporaries in `dir` (those whose name starts with `prefix`, when given) that a
/// process no longer running left (killed by SIGKILL, say): their pid is not alive. Returns
/// their names. Never follows a symbolic link; never throws.
std::vector<std::string> RemoveStaleTemporaries(const std::filesystem::path& dir,
                                                const std::string& prefix = "");

/// An exclusive lock on an output directory (flock on DIR/.lock), held while this lives.
class DirectoryLock {
 public:
  /// Creates `dir` if needed and locks it, then removes the temporaries that dead processes
  /// left in it (RemoveStaleTemporaries). The lock file is opened with O_NOFOLLOW and must be a
  /// regular file. Throws OutputLockedError naming the holder's pid when another process holds
  /// it, or when the lock is a symbolic link or not a regular file (refused, never followed),
  /// std::runtime_error on I/O errors.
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
/// The journal of a study directory (app/study/journal.h): a directory holding one is a study's.
inline constexpr const char* kStudyJournalName = "journal.jsonl";

/// Throws OutputDirectoryError when `dir` holds a study (its journal, or a manifest listing
/// it): what `run` writes (its files, frames, a video) must not go there. `what` names the
/// option ("--out").
void RefuseStudyDirectory(const std::filesystem::path& dir, const std::string& what);

/// The converse, for `batch`: throws OutputDirectoryError when `dir` holds a run (no study
/// journal, but a run's timeseries.csv or scene.resolved.yaml, or a manifest listing one).
void RefuseRunDirectory(const std::filesystem::path& dir, const std::string& what);
/// Writes DIR/manifest.json (atomically, last of a run's files).
void WriteManifest(const std::filesystem::path& dir, const std::string& run_id,
                   const std::vector<FileDigest>& files);

enum class RunDirectoryState { kOk, kPartial, kMixed };

struct RunDirectoryCheck {
  RunDirectoryState state = RunDirectoryState::kOk;
  std::string run_id;                 ///< the manifest's, when there is one
  std::vector<std::string> problems;  ///< one line per problem, naming the file
};

/// Checks a study directory's journal (given its path); returns one line per problem. The
/// study's own verification plugs in here (CheckRunDirectory calls it for a study directory).
using StudyJournalCheck = std::function<std::vector<std::string>(const std::filesystem::path&)>;

/// Checks a run or study directory against its manifest: every listed file present with its
/// size and hash (else mixed, or partial when missing), summary.json's run_id the
/// manifest's, no manifest (partial: the run never finished writing), every file a run (or
/// a study) always writes listed (else partial), no temporary left (partial). Opens regular
/// files inside `dir` only: a listed name must be a plain file name (no `/`, not `..`), and a
/// symbolic link, a directory or a FIFO is a problem, never followed or read (never blocks).
/// `journal_check`, when given, is called for a study directory's journal (its problems make
/// the directory mixed).
RunDirectoryCheck CheckRunDirectory(const std::filesystem::path& dir,
                                    const StudyJournalCheck& journal_check = {});

}  // namespace rt
