#include "app/common/task_queue.h"

namespace rt {

TaskQueue::TaskQueue(int threads, std::function<std::string(int64_t)> work)
    : work_(std::move(work)), pool_(std::max(threads, 1) + 1) {
  // every worker of the pool runs the queue's loop (the owner's thread keeps the coordination)
  for (int k = 0; k < pool_.workers(); ++k)
    pool_.Start(k, TaskRef([](void* self) { static_cast<TaskQueue*>(self)->Loop(); }, this));
}

TaskQueue::~TaskQueue() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    tasks_.clear();
  }
  wake_.notify_all();
  for (int k = 0; k < pool_.workers(); ++k) {
    try {
      pool_.Wait(k);
    } catch (...) {  // Loop catches everything itself; nothing can arrive here
    }
  }
}

void TaskQueue::Submit(int64_t task) {
  {
    std::lock_guard lock(mutex_);
    tasks_.push_back(task);
  }
  ++in_flight_;
  wake_.notify_one();
}

std::optional<std::string> TaskQueue::Wait(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  done_.wait_for(lock, timeout, [this] { return !results_.empty() || error_; });
  if (error_) std::rethrow_exception(error_);
  if (results_.empty()) return std::nullopt;
  std::string line = std::move(results_.front());
  results_.pop_front();
  --in_flight_;
  return line;
}

void TaskQueue::Loop() {
  for (;;) {
    int64_t task = 0;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !tasks_.empty(); });
      if (stop_) return;
      task = tasks_.front();
      tasks_.pop_front();
    }
    try {
      std::string line = work_(task);
      std::lock_guard lock(mutex_);
      results_.push_back(std::move(line));
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
      done_.notify_all();
      return;
    }
    done_.notify_one();
  }
}

}  // namespace rt
