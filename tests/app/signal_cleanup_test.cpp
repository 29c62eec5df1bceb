// What a catchable signal cleans up (app/common/signal_cleanup.h): registered temporaries
// removed, registered children killed, exit 128 + the signal; released ones left alone.
#include "app/common/signal_cleanup.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/cli_util.h"

namespace {

namespace fs = std::filesystem;

class SignalCleanupTest : public rt::test::TempDirTest {
 protected:
  SignalCleanupTest() : TempDirTest("regiontrack_signals_") {}
  /// Runs `body` in a child process and returns its wait status.
  template <typename Body>
  static int InChild(Body&& body) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      body();
      ::_exit(0);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
  }
};

TEST_F(SignalCleanupTest, ASignalRemovesRegisteredTemporariesAndExits128PlusIt) {
  const fs::path registered = dir_ / ".a.tmp-1-0", released = dir_ / ".b.tmp-1-1";
  for (const int signal_number : {SIGINT, SIGTERM, SIGHUP}) {
    const int status = InChild([&] {
      rt::InstallSignalCleanup();
      rt::SignalCleanupFile a(registered.c_str());
      std::ofstream(registered) << "partial";
      a.Created();
      rt::SignalCleanupFile b(released.c_str());
      std::ofstream(released) << "renamed into place";
      b.Created();
      b.Release();
      ::raise(signal_number);
      ::_exit(99);  // not reached
    });
    ASSERT_TRUE(WIFEXITED(status)) << "died of signal " << WTERMSIG(status);
    EXPECT_EQ(WEXITSTATUS(status), 128 + signal_number);
    EXPECT_FALSE(fs::exists(registered)) << "a registered temporary was left";
    EXPECT_TRUE(fs::exists(released)) << "a released file was removed";
    fs::remove(released);
  }
}

TEST_F(SignalCleanupTest, ASignalKillsRegisteredChildren) {
  const fs::path pid_file = dir_ / "child.pid";
  const int status = InChild([&] {
    rt::InstallSignalCleanup();
    const pid_t child = ::fork();
    if (child == 0) {
      for (;;) ::pause();
    }
    std::ofstream(pid_file) << child;
    rt::SignalCleanupChild registered(child);
    ::raise(SIGTERM);
    ::_exit(99);
  });
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 143);
  const pid_t child = std::stoi(rt::test::ReadFile(pid_file));
  const bool running = ::kill(child, 0) == 0;
  if (running) ::kill(child, SIGKILL);
  EXPECT_FALSE(running) << "the registered child is still running";
}

TEST_F(SignalCleanupTest, ASignalRemovesTheRegisteredFrames) {
  const fs::path frames = dir_ / "frames";
  fs::create_directories(frames);
  for (const char* name : {"frame_000000.png", "frame_000001.png", "frame_000002.png", "other"})
    std::ofstream(frames / name) << "png";
  const int status = InChild([&] {
    rt::InstallSignalCleanup();
    rt::SignalCleanupFrames written(frames.c_str());
    written.Written(2);  // frame_000002.png is an earlier run's
    ::raise(SIGINT);
    ::_exit(99);
  });
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_FALSE(fs::exists(frames / "frame_000000.png"));
  EXPECT_FALSE(fs::exists(frames / "frame_000001.png"));
  EXPECT_TRUE(fs::exists(frames / "frame_000002.png"));
  EXPECT_TRUE(fs::exists(frames / "other"));
}

TEST_F(SignalCleanupTest, AnIgnoredSignalStaysIgnored) {
  const int status = InChild([&] {
    ::signal(SIGHUP, SIG_IGN);  // nohup
    rt::InstallSignalCleanup();
    ::raise(SIGHUP);
    ::_exit(7);
  });
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 7);
}

}  // namespace
