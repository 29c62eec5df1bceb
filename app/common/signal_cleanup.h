#pragma once
/// What a catchable signal (SIGINT, SIGTERM, SIGHUP) cleans up before the process exits.
///
/// The output writer (output_writer.h) registers each temporary here before it creates it and
/// releases it once it is renamed or removed; the frame recorder registers ffmpeg and the frames
/// it wrote. The handler kills and reaps the registered children (so that none creates a file
/// afterwards), unlinks the registered temporaries and frames and exits with 128 + the signal
/// (130, 143, 129). It calls only
/// async-signal-safe functions (kill, waitpid, unlink, nanosleep, _exit) on a fixed table of
/// atomics and preallocated paths, so it works wherever the signal lands: in a step, in a
/// worker thread of a study, while the final files are synced and renamed. What a signal
/// that cannot be caught (SIGKILL) leaves, the next writer of the directory removes
/// (RemoveStaleTemporaries in output_writer.h).
#include <sys/types.h>

namespace rt {

/// Installs the handlers for SIGINT, SIGTERM and SIGHUP (once; later calls do nothing).
void InstallSignalCleanup();

/// A temporary file removed by the handler while registered. Register before creating the
/// file, Created() once it exists, destroy (or Release()) once it is renamed or removed. When
/// the table is full the file is not covered (the next writer of its directory removes it).
class SignalCleanupFile {
 public:
  /// Registers `path` (before the file is created). While a signal is being handled this
  /// blocks (the process is exiting) so that no file is created behind the handler's back.
  explicit SignalCleanupFile(const char* path) noexcept;
  ~SignalCleanupFile() { Release(); }
  SignalCleanupFile(const SignalCleanupFile&) = delete;
  SignalCleanupFile& operator=(const SignalCleanupFile&) = delete;
  /// The file now exists (the handler waits a little for a registered file being created).
  void Created() noexcept;
  /// No longer removed by the handler (renamed into place or removed). Idempotent.
  void Release() noexcept;

 private:
  int slot_ = -1;
};

/// The frames `frame_000000.png` ... `frame_{count - 1}` a run wrote into a directory, removed
/// by the handler while registered (a run stopped by a signal leaves no partial frames, like a
/// run that fails). Release() once the run's outputs are committed.
class SignalCleanupFrames {
 public:
  explicit SignalCleanupFrames(const char* dir) noexcept;
  ~SignalCleanupFrames() { Release(); }
  SignalCleanupFrames(const SignalCleanupFrames&) = delete;
  SignalCleanupFrames& operator=(const SignalCleanupFrames&) = delete;
  /// `count` frames have been written (before the next one is begun).
  void Written(long count) noexcept;
  /// Idempotent.
  void Release() noexcept;

 private:
  int slot_ = -1;
};

/// A child process (ffmpeg) killed with SIGKILL and reaped by the handler while registered.
class SignalCleanupChild {
 public:
  explicit SignalCleanupChild(pid_t pid) noexcept;
  ~SignalCleanupChild() { Release(); }
  SignalCleanupChild(const SignalCleanupChild&) = delete;
  SignalCleanupChild& operator=(const SignalCleanupChild&) = delete;
  /// Before the child is waited for. Idempotent.
  void Release() noexcept;

 private:
  int slot_ = -1;
};

}  // namespace rt
