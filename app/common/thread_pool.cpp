#include "app/common/thread_pool.h"

namespace rt {

ThreadPool::ThreadPool(int threads) : workers_(threads > 1 ? threads - 1 : 0) {
  for (int i = 0; i < static_cast<int>(workers_.size()); ++i)
    workers_[i].thread = std::thread([this, i] { Loop(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (Worker& w : workers_) w.thread.join();
}

void ThreadPool::Loop(int index) {
  Worker& w = workers_[index];
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || w.has_job; });
      if (!w.has_job) return;  // stop_ with nothing left to do
      job = std::move(w.job);
    }
    job();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      w.has_job = false;
    }
    done_.notify_all();
  }
}

void ThreadPool::Post(int index, std::function<void()> job) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    workers_[index].job = std::move(job);
    workers_[index].has_job = true;
  }
  wake_.notify_all();
}

void ThreadPool::Wait(int index) {
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [&] { return !workers_[index].has_job; });
}

void ThreadPool::For(int n, const std::function<void(int, int)>& body) {
  const int parts = std::min(size(), std::max(n, 1));
  if (parts <= 1) {
    if (n > 0) body(0, n);
    return;
  }
  auto bound = [n, parts](int k) { return static_cast<int>(static_cast<long>(n) * k / parts); };
  for (int k = 1; k < parts; ++k)
    Post(k - 1, [&body, b = bound(k), e = bound(k + 1)] { body(b, e); });
  body(0, bound(1));
  for (int k = 1; k < parts; ++k) Wait(k - 1);
}

ParallelFor ThreadPool::AsParallelFor() {
  return [this](int n, const std::function<void(int, int)>& body) { For(n, body); };
}

void ThreadPool::Async(std::function<void()> task) {
  if (workers_.empty()) {
    task();
    return;
  }
  Post(static_cast<int>(workers_.size()) - 1, std::move(task));
}

void ThreadPool::WaitAsync() {
  if (!workers_.empty()) Wait(static_cast<int>(workers_.size()) - 1);
}

}  // namespace rt
