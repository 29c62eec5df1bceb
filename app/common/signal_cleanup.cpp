#include "app/common/signal_cleanup.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <ctime>

namespace rt {
namespace {

constexpr int kFileSlots = 256, kChildSlots = 16, kPathBytes = 4096;
/// A file slot: kFree, kFilling (its path being copied), kCreating (the path is written, the
/// file may not exist yet), kCreated, or taken by the handler (kClaimed, never freed again).
enum SlotState : int { kFree = 0, kCreating = 1, kCreated = 2, kClaimed = 3, kFilling = 4 };

struct FileSlot {
  std::atomic<int> state{kFree};
  char path[kPathBytes];
};

FileSlot g_files[kFileSlots];

constexpr int kFrameSlots = 4;
/// A frames directory: kFree, kFilling, kCreated (registered), kClaimed; `count` frames.
struct FramesSlot {
  std::atomic<int> state{kFree};
  std::atomic<long> count{0};
  char dir[kPathBytes];
};
FramesSlot g_frames[kFrameSlots];
std::atomic<pid_t> g_children[kChildSlots];
std::atomic<bool> g_exiting{false};
std::atomic<bool> g_installed{false};
static_assert(std::atomic<int>::is_always_lock_free && std::atomic<pid_t>::is_always_lock_free &&
              std::atomic<bool>::is_always_lock_free);

/// The process is exiting from the handler on another thread: never return.
[[noreturn]] void WaitForExit() {
  for (;;) ::pause();
}

void Sleep(long nanoseconds) {
  timespec t{0, nanoseconds};
  ::nanosleep(&t, nullptr);
}

/// Unlinks dir/frame_NNNNNN.png for every frame of the slot (async-signal-safe formatting).
void RemoveFrames(FramesSlot& slot) {
  char path[kPathBytes + 32];
  size_t n = 0;
  while (slot.dir[n] != '\0') {
    path[n] = slot.dir[n];
    ++n;
  }
  const char* prefix = "/frame_";
  for (const char* p = prefix; *p; ++p) path[n++] = *p;
  const long count = slot.count.load();
  for (long k = 0; k < count; ++k) {
    char digits[24];
    int d = 0;
    for (long v = k; v > 0 || d < 6; v /= 10) digits[d++] = static_cast<char>('0' + v % 10);
    size_t at = n;
    while (d > 0) path[at++] = digits[--d];
    for (const char* p = ".png"; *p; ++p) path[at++] = *p;
    path[at] = '\0';
    ::unlink(path);
  }
}

void Handle(int signal_number) {
  if (g_exiting.exchange(true)) WaitForExit();  // a second signal: the first one cleans up
  for (std::atomic<pid_t>& child : g_children) {
    const pid_t pid = child.exchange(0);
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
  for (FileSlot& slot : g_files) {
    // a file being created on another thread: let its open() finish (50 ms at most; on this
    // very thread it never will)
    for (int k = 0; k < 50 && (slot.state.load() == kCreating || slot.state.load() == kFilling);
         ++k)
      Sleep(1000000);
    const int state = slot.state.exchange(kClaimed);
    if (state == kCreating || state == kCreated) ::unlink(slot.path);
  }
  for (FramesSlot& slot : g_frames)
    if (slot.state.exchange(kClaimed) == kCreated) RemoveFrames(slot);
  ::_exit(128 + signal_number);
}

}  // namespace

void InstallSignalCleanup() {
  if (g_installed.exchange(true)) return;
  struct sigaction action;
  std::memset(&action, 0, sizeof action);
  action.sa_handler = Handle;
  sigemptyset(&action.sa_mask);
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&action.sa_mask, s);
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction previous;
    // a signal ignored by the parent (nohup, a shell's background job) stays ignored
    if (::sigaction(s, nullptr, &previous) == 0 && previous.sa_handler == SIG_IGN) continue;
    ::sigaction(s, &action, nullptr);
  }
}

SignalCleanupFile::SignalCleanupFile(const char* path) noexcept {
  if (std::strlen(path) >= kPathBytes) return;
  for (int k = 0; k < kFileSlots; ++k) {
    int expected = kFree;
    if (!g_files[k].state.compare_exchange_strong(expected, kFilling)) continue;
    std::strcpy(g_files[k].path, path);
    g_files[k].state.store(kCreating);
    slot_ = k;
    break;
  }
  // after the slot is visible: either the handler sees it, or this sees the handler
  if (g_exiting.load()) WaitForExit();
}

void SignalCleanupFile::Created() noexcept {
  if (slot_ < 0) return;
  int expected = kCreating;
  g_files[slot_].state.compare_exchange_strong(expected, kCreated);
}

void SignalCleanupFile::Release() noexcept {
  if (slot_ < 0) return;
  int state = g_files[slot_].state.load();
  // a slot the handler claimed stays claimed (the process is exiting)
  while ((state == kCreating || state == kCreated) &&
         !g_files[slot_].state.compare_exchange_weak(state, kFree)) {
  }
  slot_ = -1;
}

SignalCleanupFrames::SignalCleanupFrames(const char* dir) noexcept {
  if (std::strlen(dir) >= kPathBytes) return;
  for (int k = 0; k < kFrameSlots; ++k) {
    int expected = kFree;
    if (!g_frames[k].state.compare_exchange_strong(expected, kFilling)) continue;
    std::strcpy(g_frames[k].dir, dir);
    g_frames[k].count.store(0);
    g_frames[k].state.store(kCreated);
    slot_ = k;
    break;
  }
  if (g_exiting.load()) WaitForExit();
}

void SignalCleanupFrames::Written(long count) noexcept {
  if (slot_ >= 0) g_frames[slot_].count.store(count);
}

void SignalCleanupFrames::Release() noexcept {
  if (slot_ < 0) return;
  int expected = kCreated;
  g_frames[slot_].state.compare_exchange_strong(expected, kFree);
  slot_ = -1;
}

SignalCleanupChild::SignalCleanupChild(pid_t pid) noexcept {
  for (int k = 0; k < kChildSlots; ++k) {
    pid_t expected = 0;
    if (g_children[k].compare_exchange_strong(expected, pid)) {
      slot_ = k;
      break;
    }
  }
  if (g_exiting.load()) WaitForExit();
}

void SignalCleanupChild::Release() noexcept {
  if (slot_ < 0) return;
  g_children[slot_].store(0);
  slot_ = -1;
}

}  // namespace rt
