// The one thread pool: every index exactly once, results independent of the thread count,
// exceptions from any chunk or task reach the caller (never std::terminate).
#include "app/common/thread_pool.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace rt {
namespace {

/// Limits this process's address space to what it maps now plus `extra` bytes, so that only a
/// few more thread stacks fit (for a death test's child process).
void LimitAddressSpace(long extra) {
  long pages = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld", &pages) != 1) pages = 0;
    std::fclose(f);
  }
  const rlim_t limit = static_cast<rlim_t>(pages * sysconf(_SC_PAGE_SIZE) + extra);
  const rlimit r{limit, limit};
  setrlimit(RLIMIT_AS, &r);
}

/// In a child process whose address space holds a few thread stacks only: 0 when a pool of
/// `threads` throws ThreadStartError (and its started threads are joined), 1 when it starts,
/// 2 for any other exception; SIGALRM when the constructor hangs.
[[noreturn]] void StartPoolUnderLimit(int threads) {
  alarm(20);
  LimitAddressSpace(64L << 20);
  int status = 1;
  try {
    ThreadPool pool(threads);
  } catch (const ThreadStartError& e) {
    status = std::string(e.what()).find("cannot start thread") != std::string::npos ? 0 : 3;
  } catch (...) {
    status = 2;
  }
  std::_Exit(status);
}

TEST(ThreadPoolDeathTest, AThreadThatCannotStartIsAnErrorNotAHang) {
  // a thousand 8 MB stacks do not fit in 64 MB: the constructor must stop the threads it had
  // started and throw (it deadlocked or called std::terminate)
  EXPECT_EXIT(StartPoolUnderLimit(1000), testing::ExitedWithCode(0), "");
}

TEST(ThreadPool, ForCoversEveryIndexOnceForEveryThreadCount) {
  for (int threads : {1, 2, 3, 5}) {
    ThreadPool pool(threads);
    for (int n : {0, 1, 2, 7, 1000}) {
      std::vector<int> hits(static_cast<size_t>(n), 0);
      pool.For(n, [&](int begin, int end) {
        for (int i = begin; i < end; ++i) ++hits[static_cast<size_t>(i)];
      });
      for (int i = 0; i < n; ++i) ASSERT_EQ(hits[static_cast<size_t>(i)], 1) << threads << " " << n;
    }
  }
}

TEST(ThreadPool, AsParallelForRunsThroughThePool) {
  ThreadPool pool(3);
  const ParallelFor parallel = pool.AsParallelFor();
  std::vector<double> out(100, 0.0);
  parallel(100, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) out[static_cast<size_t>(i)] = 0.5 * i;
  });
  for (int i = 0; i < 100; ++i) EXPECT_EQ(out[static_cast<size_t>(i)], 0.5 * i);
  // the default ParallelFor is serial
  int calls = 0;
  SerialFor(10, [&](int begin, int end) {
    ++calls;
    EXPECT_EQ(begin, 0);
    EXPECT_EQ(end, 10);
  });
  EXPECT_EQ(calls, 1);
}

TEST(ThreadPool, AnExceptionInAWorkerChunkReachesTheCaller) {
  ThreadPool pool(3);
  // the last chunk runs on a worker thread
  EXPECT_THROW(pool.For(30,
                        [&](int, int end) {
                          if (end == 30) throw std::runtime_error("chunk failed");
                        }),
               std::runtime_error);
  // the caller's own chunk too, and the pool stays usable afterwards
  EXPECT_THROW(pool.For(30,
                        [&](int begin, int) {
                          if (begin == 0) throw std::logic_error("first chunk");
                        }),
               std::logic_error);
  std::atomic<int> sum{0};
  pool.For(30, [&](int begin, int end) { sum += end - begin; });
  EXPECT_EQ(sum.load(), 30);
}

TEST(ThreadPool, AnExceptionInAnAsyncTaskIsRethrownByWaitAsync) {
  for (int threads : {1, 2}) {
    ThreadPool pool(threads);
    auto task = [] { throw std::runtime_error("task failed"); };
    if (threads == 1) {
      EXPECT_THROW(pool.Async(task), std::runtime_error);  // no worker: runs at once
    } else {
      pool.Async(task);
      EXPECT_THROW(pool.WaitAsync(), std::runtime_error);
      int ran = 0;
      auto fine = [&] { ++ran; };
      pool.Async(fine);
      pool.WaitAsync();
      EXPECT_EQ(ran, 1);
    }
  }
}

TEST(EventCounter, PingPongNeverLosesAWakeUp) {
  // two threads hand a token back and forth, some rounds after a sleep on one side so that
  // the other has gone past its spin to the condition variable; a lost wake-up hangs (the
  // ctest timeout fails it)
  EventCounter ping, pong;
  constexpr uint32_t kRounds = 3000;
  std::thread other([&] {
    for (uint32_t k = 1; k <= kRounds; ++k) {
      ping.AwaitChange(k - 1);
      if (k % 500 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      pong.Set(k);
    }
  });
  for (uint32_t k = 1; k <= kRounds; ++k) {
    if (k % 700 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ping.Set(k);
    EXPECT_EQ(pong.AwaitChange(k - 1), k);
  }
  other.join();
  EXPECT_EQ(ping.Load(), kRounds);
}

TEST(ThreadPool, ManyShortTasksInARowAllRun) {
  // the spin-then-sleep hand-off, task after task (the per-step pattern of a small run)
  ThreadPool pool(2);
  long sum = 0;
  for (int k = 0; k < 20000; ++k) {
    auto task = [&sum, k] { sum += k; };
    pool.Async(task);
    if (k % 5000 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    pool.WaitAsync();
    EXPECT_TRUE(pool.AsyncDone());
  }
  EXPECT_EQ(sum, 20000L * 19999 / 2);
}

}  // namespace
}  // namespace rt
