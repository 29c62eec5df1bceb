#include "app/common/thread_pool.h"

#include <algorithm>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace rt {
namespace {

void Pause() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#endif
}

/// Waits until `counter` differs from `old` (acquire): spins briefly, then sleeps in the
/// futex; returns the new value.
uint32_t AwaitChange(const std::atomic<uint32_t>& counter, uint32_t old) {
  for (int k = 0; k < ThreadPool::kSpinIterations; ++k) {
    const uint32_t now = counter.load(std::memory_order_acquire);
    if (now != old) return now;
    Pause();
  }
  for (;;) {
    counter.wait(old, std::memory_order_acquire);
    const uint32_t now = counter.load(std::memory_order_acquire);
    if (now != old) return now;
  }
}

}  // namespace

ThreadPool::ThreadPool(int threads) : workers_(threads > 1 ? threads - 1 : 0) {
  for (int i = 0; i < static_cast<int>(workers_.size()); ++i)
    workers_[i].thread = std::thread([this, i] { Loop(i); });
}

ThreadPool::~ThreadPool() {
  for (Worker& w : workers_) {
    // wait for the started task, if any (its exception is dropped)
    const uint32_t started = w.started.load(std::memory_order_relaxed);
    for (uint32_t done = w.finished.load(std::memory_order_acquire); done != started;)
      done = AwaitChange(w.finished, done);
  }
  stop_.store(true, std::memory_order_relaxed);
  for (Worker& w : workers_) {
    w.started.fetch_add(1, std::memory_order_release);  // wakes the worker, which sees stop_
    w.started.notify_one();
  }
  for (Worker& w : workers_) w.thread.join();
}

void ThreadPool::Loop(int index) {
  Worker& w = workers_[index];
  uint32_t seen = 0;
  for (;;) {
    seen = AwaitChange(w.started, seen);
    if (stop_.load(std::memory_order_relaxed)) return;  // published by the release bump
    std::exception_ptr error;
    try {
      w.job();
    } catch (...) {
      error = std::current_exception();
    }
    w.error = error;
    w.finished.store(seen, std::memory_order_release);
    w.finished.notify_one();
  }
}

void ThreadPool::Start(int worker, TaskRef task) {
  Worker& w = workers_[worker];
  w.job = task;
  w.error = nullptr;
  w.started.fetch_add(1, std::memory_order_release);
  w.started.notify_one();
}

void ThreadPool::Wait(int worker) {
  Worker& w = workers_[worker];
  const uint32_t started = w.started.load(std::memory_order_relaxed);
  for (uint32_t done = w.finished.load(std::memory_order_acquire); done != started;)
    done = AwaitChange(w.finished, done);
  std::exception_ptr error;
  std::swap(error, w.error);
  if (error) std::rethrow_exception(error);
}

namespace {

/// One chunk of a For: what a worker runs (lives on the caller's stack until For returns).
struct Chunk {
  RangeBody* body;
  int begin, end;
  void operator()() const { (*body)(begin, end); }
};

}  // namespace

void ThreadPool::For(int n, RangeBody body) {
  const int parts = std::min(size(), std::max(n, 1));
  if (parts <= 1) {
    if (n > 0) body(0, n);
    return;
  }
  constexpr int kMaxInline = 64;  // chunks kept on the stack; more threads than this share
  const int used = std::min(parts, kMaxInline);
  auto bound = [n, used](int k) { return static_cast<int>(static_cast<long>(n) * k / used); };
  Chunk chunks[kMaxInline];
  for (int k = 1; k < used; ++k) {
    chunks[k] = Chunk{&body, bound(k), bound(k + 1)};
    Start(k - 1, TaskRef(chunks[k]));
  }
  std::exception_ptr first;
  try {
    body(0, bound(1));
  } catch (...) {
    first = std::current_exception();
  }
  for (int k = 1; k < used; ++k) {
    try {
      Wait(k - 1);
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  if (first) std::rethrow_exception(first);
}

ParallelFor ThreadPool::AsParallelFor() {
  return ParallelFor{this, [](void* pool, int n, RangeBody body) {
                       static_cast<ThreadPool*>(pool)->For(n, body);
                     }};
}

void ThreadPool::Async(TaskRef task) {
  if (workers_.empty()) {
    task();
    return;
  }
  Start(static_cast<int>(workers_.size()) - 1, task);
}

void ThreadPool::WaitAsync() {
  if (!workers_.empty()) Wait(static_cast<int>(workers_.size()) - 1);
}

bool ThreadPool::AsyncDone() const {
  if (workers_.empty()) return true;
  const Worker& w = workers_.back();
  return w.finished.load(std::memory_order_acquire) == w.started.load(std::memory_order_relaxed);
}

}  // namespace rt
