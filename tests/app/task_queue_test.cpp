// The study's workers on the one pool: every task's line arrives once whatever the thread
// count, and an exception escaping a task reaches the owner (never std::terminate).
#include "app/common/task_queue.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

namespace rt {
namespace {

std::set<std::string> RunAll(int threads, int tasks) {
  TaskQueue queue(threads, [](int64_t task) { return std::to_string(task * task); });
  for (int t = 0; t < tasks; ++t) queue.Submit(t);
  std::set<std::string> lines;
  while (queue.in_flight() > 0)
    if (std::optional<std::string> line = queue.Wait(std::chrono::milliseconds(1000)))
      lines.insert(*line);
  return lines;
}

TEST(TaskQueue, EveryTaskOnceForEveryThreadCount) {
  const std::set<std::string> one = RunAll(1, 50);
  EXPECT_EQ(one.size(), 50u);
  EXPECT_EQ(RunAll(2, 50), one);
  EXPECT_EQ(RunAll(4, 50), one);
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

}  // namespace
}  // namespace rt
