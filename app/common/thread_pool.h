#pragma once
/// A small persistent thread pool for the per-step loops of one simulation.
///
/// Hand-written rather than taken from a library: the step needs two things only, a blocking
/// parallel-for over robots (core's ParallelFor) and one asynchronous task (the separation
/// monitor overlapping the physics step), with a per-step synchronisation cost of a few
/// microseconds; Debian's TBB would add a large dependency for that.
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "core/parallel.h"

namespace rt {

class ThreadPool {
 public:
  /// `threads` >= 1 threads in all: the caller plus threads - 1 workers.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  /// Runs body over [0, n) split into size() contiguous chunks (the caller runs the first) and
  /// returns when all are done. Must not be called while an Async task runs.
  void For(int n, const std::function<void(int, int)>& body);
  /// A ParallelFor bound to this pool.
  ParallelFor AsParallelFor();

  /// Starts `task` on the last worker (or runs it at once when the pool has no worker).
  void Async(std::function<void()> task);
  /// Waits for the task started by Async.
  void WaitAsync();

 private:
  struct Worker {
    std::thread thread;
    std::function<void()> job;
    bool has_job = false;
  };
  void Loop(int index);
  void Post(int index, std::function<void()> job);
  void Wait(int index);

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<Worker> workers_;
  bool stop_ = false;
};

}  // namespace rt
