#pragma once
/// The one thread pool of regiontrack: the per-step loops of one simulation (core's
/// ParallelFor), the separation monitor overlapping the physics step, and the workers of a
/// study (app/common/task_queue.h).
///
/// Hand-written rather than taken from a library: the step needs a blocking parallel-for over
/// robots and one asynchronous task with a per-step synchronisation cost of a few microseconds,
/// and nothing on the step's path may allocate; Debian's TBB would add a large dependency for
/// that. Tasks are non-owning references (function pointer + context, like Box2D's
/// b2TaskCallback), so starting one never allocates. An exception thrown by a task is caught
/// on its thread and rethrown to the caller by the call that waits for it (never
/// std::terminate).
///
/// Hand-off: a worker and the caller meet on two counters per worker (jobs started, jobs
/// finished). Each side first spins (pauses for at most the pool's spin time), then sleeps on a
/// condition variable, so a step's hand-off costs a few atomic operations when the other side is
/// close, and an idle worker sleeps instead of burning its core. Waking is a plain
/// store-and-check when nobody sleeps (the mutex is taken only then). The default spin (5 us)
/// suits loops that post work back to back; a pool that posts one task per simulation step
/// (about 50 us apart) needs a spin longer than the step, or its worker sleeps between every
/// two steps and each hand-off pays a futex wake on the caller plus the sleeper's wake-up
/// (docs/performance.md).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <vector>

#include "core/parallel.h"

namespace rt {

/// A non-owning reference to a callable `void()`; the callable must outlive the task.
class TaskRef {
 public:
  TaskRef() = default;
  template <class F, class = std::enable_if_t<!std::is_same_v<std::remove_cvref_t<F>, TaskRef> &&
                                              std::is_invocable_v<F&>>>
  TaskRef(F& task)  // NOLINT(google-explicit-constructor)
      : object_(static_cast<void*>(&task)),
        call_([](void* object) { (*static_cast<F*>(object))(); }) {}
  TaskRef(void (*call)(void* context), void* context) : object_(context), call_(call) {}

  void operator()() const { call_(object_); }
  explicit operator bool() const { return call_ != nullptr; }

 private:
  void* object_ = nullptr;
  void (*call_)(void* object) = nullptr;
};

/// A counter one thread bumps and another waits on: spin, then sleep on the condition
/// variable (a sleeper announces itself in `sleepers` before its last check, and a bump
/// looks at `sleepers` after it, so one of the two always sees the other).
class EventCounter {
 public:
  uint32_t Load() const { return value.load(std::memory_order_acquire); }
  void Set(uint32_t v);
  /// Waits until the value differs from `old`, spinning for at most `spin` before sleeping;
  /// returns the new value.
  uint32_t AwaitChange(uint32_t old, std::chrono::nanoseconds spin = kDefaultSpin);
  /// Spin before sleeping by default (256 pauses on this machine's EPYC, 20 ns each).
  static constexpr std::chrono::nanoseconds kDefaultSpin{5'000};

 private:
  std::atomic<uint32_t> value{0};
  std::atomic<int> sleepers{0};
  std::mutex mutex;
  std::condition_variable wake;
};

/// A thread pool that could not start all its threads (the process's thread or address-space
/// limit): the threads it had started are stopped and joined before this is thrown.
class ThreadStartError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ThreadPool {
 public:
  /// `threads` >= 1 threads in all: the caller plus threads - 1 workers. `spin`: how long an
  /// idle worker, and the caller waiting for a worker, spin before they sleep. Throws
  /// ThreadStartError when a worker cannot be started.
  explicit ThreadPool(int threads, std::chrono::nanoseconds spin = EventCounter::kDefaultSpin);
  /// Waits for every started task (their exceptions are dropped), then joins the workers.
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  int workers() const { return static_cast<int>(workers_.size()); }

  /// Runs body over [0, n) split into size() contiguous chunks (the caller runs the first) and
  /// returns when all are done; rethrows the exception of the lowest chunk that threw. Must not
  /// be called while a started task runs.
  void For(int n, RangeBody body);
  /// A ParallelFor bound to this pool (For), for core/.
  ParallelFor AsParallelFor();

  /// Starts `task` on worker `worker` (0 <= worker < workers()), which must be idle.
  void Start(int worker, TaskRef task);
  /// Waits for worker `worker`'s task and rethrows its exception, if any.
  void Wait(int worker);

  /// Starts `task` on the last worker (or runs it at once when the pool has no worker).
  void Async(TaskRef task);
  /// Waits for the task started by Async and rethrows its exception.
  void WaitAsync();
  /// True when the task started by Async has returned (or none was started): WaitAsync would
  /// not block.
  bool AsyncDone() const;

 private:
  // each worker on its own cache lines: the counters are polled while spinning
  struct alignas(64) Worker {
    std::thread thread;
    TaskRef job;               // written by the caller before `started` is bumped
    std::exception_ptr error;  // written by the worker before `finished` is bumped
    EventCounter started;      // jobs started (or the stop signal's bump)
    EventCounter finished;     // jobs finished
  };
  void Loop(int index);
  /// Stops and joins every started worker (each idle).
  void StopWorkers() noexcept;

  std::chrono::nanoseconds spin_;
  std::vector<Worker> workers_;  // sized once (atomics do not move)
  std::atomic<bool> stop_{false};
};

}  // namespace rt
