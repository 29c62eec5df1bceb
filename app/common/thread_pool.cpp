#include "app/common/thread_pool.h"

#include <algorithm>

namespace rt {

ThreadPool::ThreadPool(int threads) : workers_(threads > 1 ? threads - 1 : 0) {
  for (int i = 0; i < static_cast<int>(workers_.size()); ++i)
    workers_[i].thread = std::thread([this, i] { Loop(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] {
      return std::none_of(workers_.begin(), workers_.end(),
                          [](const Worker& w) { return w.has_job; });
    });
    stop_ = true;
  }
  wake_.notify_all();
  for (Worker& w : workers_) w.thread.join();
}

void ThreadPool::Loop(int index) {
  Worker& w = workers_[index];
  for (;;) {
    TaskRef job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || w.has_job; });
      if (!w.has_job) return;  // stop_ with nothing left to do
      job = w.job;
    }
    std::exception_ptr error;
    try {
      job();
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      w.error = error;
      w.has_job = false;
    }
    done_.notify_all();
  }
}

void ThreadPool::Start(int worker, TaskRef task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    workers_[worker].job = task;
    workers_[worker].has_job = true;
    workers_[worker].error = nullptr;
  }
  wake_.notify_all();
}

void ThreadPool::Wait(int worker) {
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return !workers_[worker].has_job; });
    std::swap(error, workers_[worker].error);
  }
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

}  // namespace rt
