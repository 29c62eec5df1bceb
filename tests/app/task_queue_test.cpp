// The study's workers on the one pool: every task's line arrives once whatever the thread
// count, and an exception escaping a task reaches the owner (never std::terminate).
#include "app/common/task_queue.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace rt {
namespace {

/// Runs `tasks` tasks on `threads` workers; counts how often the work ran for each task and
/// how often each line came back (a task that ran twice, or a line returned twice, shows).
struct Counts {
  std::vector<int> executed;  // per task, by the work function
  std::map<std::string, int> returned;
};
Counts RunAll(int threads, int tasks) {
  Counts counts;
  counts.executed.assign(tasks, 0);
  std::mutex mutex;
  {
    TaskQueue queue(threads, [&](int64_t task) {
      const std::lock_guard<std::mutex> lock(mutex);
      ++counts.executed[static_cast<size_t>(task)];
      return std::to_string(task * task);
    });
    for (int t = 0; t < tasks; ++t) queue.Submit(t);
    while (queue.in_flight() > 0)
      if (std::optional<std::string> line = queue.Wait(std::chrono::milliseconds(1000)))
        ++counts.returned[*line];
  }  // the workers are joined: nothing runs after this
  return counts;
}

TEST(TaskQueue, EveryTaskOnceForEveryThreadCount) {
  for (const int threads : {1, 2, 4}) {
    SCOPED_TRACE(threads);
    const Counts c = RunAll(threads, 50);
    for (int t = 0; t < 50; ++t) {
      EXPECT_EQ(c.executed[static_cast<size_t>(t)], 1) << "task " << t;
      EXPECT_EQ(c.returned.count(std::to_string(t * t)) ? c.returned.at(std::to_string(t * t)) : 0,
                1)
          << "task " << t;
    }
    EXPECT_EQ(c.returned.size(), 50u);
  }
}

TEST(TaskQueue, AnExceptionFromATaskReachesTheOwner) {
  TaskQueue queue(2, [](int64_t task) -> std::string {
    if (task == 3) throw std::runtime_error("task 3 failed");
    return std::to_string(task);
  });
  for (int t = 0; t < 6; ++t) queue.Submit(t);
  bool threw = false;
  try {
    while (queue.in_flight() > 0) queue.Wait(std::chrono::milliseconds(1000));
  } catch (const std::runtime_error& e) {
    threw = true;
    EXPECT_STREQ(e.what(), "task 3 failed");
  }
  EXPECT_TRUE(threw);
}  // the destructor stops the other worker cleanly

/// In a child process with room for a few more thread stacks only (64 MB of address space
/// beyond what it maps): 0 when a queue of `threads` workers throws ThreadStartError, 1 when it
/// starts, 2 for any other exception; SIGALRM when it hangs.
[[noreturn]] void StartQueueUnderLimit(int threads) {
  alarm(20);
  long pages = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld", &pages) != 1) pages = 0;
    std::fclose(f);
  }
  const rlim_t limit = static_cast<rlim_t>(pages * sysconf(_SC_PAGE_SIZE) + (64L << 20));
  const rlimit r{limit, limit};
  setrlimit(RLIMIT_AS, &r);
  int status = 1;
  try {
    TaskQueue queue(threads, [](int64_t task) { return std::to_string(task); });
  } catch (const ThreadStartError&) {
    status = 0;
  } catch (...) {
    status = 2;
  }
  std::_Exit(status);
}

TEST(TaskQueueDeathTest, WorkersThatCannotStartAreAnErrorNotAHang) {
  EXPECT_EXIT(StartQueueUnderLimit(1000), testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace rt
