#pragma once
/// Workers of a study on the one thread pool: the owner submits task ids, `threads` workers
/// turn each into a result line, and the owner collects the lines in the order they finish
/// (the study's outputs are sorted by task id, so they do not depend on that order).
///
/// An exception escaping `work` stops that worker and is rethrown to the owner by the next
/// Wait() (never std::terminate).
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "app/common/thread_pool.h"

namespace rt {

class TaskQueue {
 public:
  TaskQueue(int threads, std::function<std::string(int64_t)> work);
  /// Drops the tasks not yet started, waits for the running ones, joins the workers.
  ~TaskQueue();
  TaskQueue(const TaskQueue&) = delete;
  TaskQueue& operator=(const TaskQueue&) = delete;

  /// Called by one thread (the owner), as are Wait() and in_flight().
  void Submit(int64_t task);
  /// A finished task's line, or nullopt after `timeout`. Rethrows a worker's exception.
  std::optional<std::string> Wait(std::chrono::milliseconds timeout);
  /// Submitted and not yet returned by Wait().
  int in_flight() const { return in_flight_; }

 private:
  void Loop();

  std::function<std::string(int64_t)> work_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::deque<int64_t> tasks_;
  std::deque<std::string> results_;
  std::exception_ptr error_;
  bool stop_ = false;
  int in_flight_ = 0;
  ThreadPool pool_;  // last member: its workers stop (in ~TaskQueue) before the rest goes
};

}  // namespace rt
