#include "app/common/thread_pool.h"

#include <algorithm>
#include <string>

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

}  // namespace

void EventCounter::Set(uint32_t v) {
  value.store(v, std::memory_order_seq_cst);
  if (sleepers.load(std::memory_order_seq_cst) > 0) {
    { std::lock_guard<std::mutex> lock(mutex); }  // a sleeper between its check and its wait
    wake.notify_one();
  }
}

uint32_t EventCounter::AwaitChange(uint32_t old, std::chrono::nanoseconds spin) {
  // spin in rounds of kRound pauses (about 0.6 us here), reading the clock between rounds
  constexpr int kRound = 32;
  const auto until = std::chrono::steady_clock::now() + spin;
  do {
    for (int k = 0; k < kRound; ++k) {
      const uint32_t now = value.load(std::memory_order_acquire);
      if (now != old) return now;
      Pause();
    }
  } while (std::chrono::steady_clock::now() < until);
  std::unique_lock<std::mutex> lock(mutex);
  sleepers.fetch_add(1, std::memory_order_seq_cst);
  uint32_t now;
  while ((now = value.load(std::memory_order_seq_cst)) == old) wake.wait(lock);
  sleepers.fetch_sub(1, std::memory_order_relaxed);
  return now;
}

ThreadPool::ThreadPool(int threads, std::chrono::nanoseconds spin)
    : spin_(spin), workers_(threads > 1 ? threads - 1 : 0) {
  const int wanted = static_cast<int>(workers_.size());
  for (int i = 0; i < wanted; ++i) {
    try {
      workers_[i].thread = std::thread([this, i] { Loop(i); });
    } catch (const std::exception& e) {
      // the workers already started are idle: stop and join them, then say what failed (a
      // joinable std::thread left behind would call std::terminate)
      StopWorkers();
      throw ThreadStartError("cannot start thread " + std::to_string(i + 2) + " of " +
                             std::to_string(wanted + 1) + " (" + e.what() +
                             "): ask for fewer threads, or raise the process's thread or "
                             "address-space limit");
    }
  }
}

ThreadPool::~ThreadPool() {
  for (Worker& w : workers_) {
    if (!w.thread.joinable()) continue;
    // wait for the started task, if any (its exception is dropped)
    const uint32_t started = w.started.Load();
    for (uint32_t done = w.finished.Load(); done != started;) done = w.finished.AwaitChange(done);
  }
  StopWorkers();
}

void ThreadPool::StopWorkers() noexcept {
  stop_.store(true, std::memory_order_relaxed);
  for (Worker& w : workers_)
    if (w.thread.joinable()) w.started.Set(w.started.Load() + 1);  // the worker sees stop_
  for (Worker& w : workers_)
    if (w.thread.joinable()) w.thread.join();
}

void ThreadPool::Loop(int index) {
  Worker& w = workers_[index];
  uint32_t seen = 0;
  for (;;) {
    seen = w.started.AwaitChange(seen, spin_);
    if (stop_.load(std::memory_order_relaxed)) return;  // published by the release bump
    std::exception_ptr error;
    try {
      w.job();
    } catch (...) {
      error = std::current_exception();
    }
    w.error = error;
    w.finished.Set(seen);
  }
}

void ThreadPool::Start(int worker, TaskRef task) {
  Worker& w = workers_[worker];
  w.job = task;
  w.error = nullptr;
  w.started.Set(w.started.Load() + 1);  // only the caller bumps it
}

void ThreadPool::Wait(int worker) {
  Worker& w = workers_[worker];
  const uint32_t started = w.started.Load();
  for (uint32_t done = w.finished.Load(); done != started;)
    done = w.finished.AwaitChange(done, spin_);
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
  return w.finished.Load() == w.started.Load();
}

}  // namespace rt
