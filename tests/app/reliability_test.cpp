// Issue 8, the run-time half, end to end through `regiontrack run` and `check`: one
// regression test per item (3 concurrent runs, 4 mixed directories, 7 non-finite values,
// 8 command-line values, 12 a full disk, 14b collision steps with monitor.check_every).
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "app/common/output_writer.h"
#include "tests/cli_util.h"

namespace {

namespace fs = std::filesystem;
using rt::test::CliResult;
using rt::test::ReadFile;

CliResult RunCli(const std::string& args) { return rt::test::RunBinary(REGIONTRACK_BINARY, args); }

std::string Scene(const char* name) {
  return std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name;
}

class ReliabilityTest : public rt::test::TempDirTest {
 protected:
  ReliabilityTest() : TempDirTest("regiontrack_reliability_") {}
  /// Names of the files in `dir`, hidden ones (the lock) excluded.
  static std::vector<std::string> Visible(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string()[0] != '.') names.push_back(e.path().filename().string());
    return names;
  }
  static bool AnyTemporary(const fs::path& dir) {
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
    return false;
  }
};

// item 3: a second run into a directory being written is refused, naming the holder's pid
TEST_F(ReliabilityTest, ASecondRunIntoALockedDirectoryIsRefusedNamingTheHolder) {
  const fs::path out = dir_ / "run";
  {
    const rt::DirectoryLock held(out);  // this test process is "the first run"
    const CliResult r = RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("pid " + std::to_string(::getpid())), std::string::npos) << r.output;
    EXPECT_TRUE(Visible(out).empty()) << "the refused run must write nothing";
  }
  const CliResult r = RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 0) << r.output;  // the lock went with its holder
}

// item 4: a run directory says which files belong to one run; `check` tells ok / mixed / partial
TEST_F(ReliabilityTest, CheckTellsACompleteRunFromAMixedOrPartialOne) {
  const fs::path out = dir_ / "run", saved = dir_ / "old_timeseries.csv";
  ASSERT_EQ(RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string()).status, 0);
  CliResult c = RunCli("check " + out.string());
  EXPECT_EQ(c.status, 0) << c.output;
  EXPECT_NE(c.output.find(": ok"), std::string::npos) << c.output;
  const std::string summary = ReadFile(out / "summary.json");
  EXPECT_NE(summary.find("\"run_id\""), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "manifest.json"));
  fs::copy_file(out / "timeseries.csv", saved);

  // a second, different run into the same directory, then an earlier run's file put back
  // (what a kill between the final renames leaves behind)
  ASSERT_EQ(
      RunCli("run " + Scene("smoke.yaml") + " --quiet --set seed=2 --out " + out.string()).status,
      0);
  EXPECT_EQ(RunCli("check " + out.string()).status, 0);
  fs::copy_file(saved, out / "timeseries.csv", fs::copy_options::overwrite_existing);
  c = RunCli("check " + out.string());
  EXPECT_EQ(c.status, 1) << c.output;
  EXPECT_NE(c.output.find("mixed"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("timeseries.csv"), std::string::npos) << c.output;

  fs::remove(out / "timeseries.csv");
  c = RunCli("check " + out.string());
  EXPECT_EQ(c.status, 1) << c.output;
  EXPECT_NE(c.output.find("partial"), std::string::npos) << c.output;

  // a run without robots.csv into a directory holding one: the old robots.csv is not its own
  ASSERT_EQ(RunCli("run " + Scene("smoke.yaml") + " --quiet --no-robots-csv --out " + out.string())
                .status,
            0);
  c = RunCli("check " + out.string());
  EXPECT_EQ(c.status, 1) << c.output;
  EXPECT_NE(c.output.find("robots.csv"), std::string::npos) << c.output;
  EXPECT_EQ(RunCli("check " + (dir_ / "nowhere").string()).status, 2);
}

// item 7: an overflowing region centre stops the run (exit 3, the reason), no inf cell written
TEST_F(ReliabilityTest, NonFiniteValuesStopTheRunWithExit3AndTheReason) {
  const fs::path out = dir_ / "inf";
  const CliResult r = RunCli("run " + Scene("paper3d.yaml") +
                             " --quiet --no-robots-csv --set duration=0.2"
                             " --set 'region.rows.0.center=[0, 1.7976931348623157e308, 0]'"
                             " --out " +
                             out.string());
  if (r.status == 2) GTEST_SKIP() << "refused at load (the loader's check): " << r.output;
  EXPECT_EQ(r.status, 3) << r.output;
  const std::string summary = ReadFile(out / "summary.json");
  EXPECT_NE(summary.find("non-finite"), std::string::npos) << summary;
  EXPECT_NE(summary.find("at t = "), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
  const std::string csv = ReadFile(out / "timeseries.csv");
  EXPECT_EQ(csv.find("inf"), std::string::npos) << csv.substr(0, 400);
  EXPECT_EQ(csv.find("nan"), std::string::npos) << csv.substr(0, 400);
  EXPECT_EQ(summary.find("\"final_max_violation\": null"), std::string::npos) << summary;
}

// item 8: every command-line value is validated: exit 2, the option and the rule named,
// nothing written
struct BadOption {
  const char* name;
  const char* args;
  const char* option;
};

class BadOptionTest : public ReliabilityTest, public ::testing::WithParamInterface<BadOption> {};

TEST_P(BadOptionTest, ExitsWith2NamingTheOptionAndWritesNothing) {
  const BadOption& bad = GetParam();
  const fs::path out = dir_ / "out";
  std::string args = bad.args;
  for (size_t at; (at = args.find("DIR")) != std::string::npos;) args.replace(at, 3, dir_.string());
  const CliResult r =
      RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string() + " " + args);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(std::string(bad.option) + ":"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("must"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out)) << "nothing written";
  EXPECT_FALSE(fs::exists(dir_ / "frames")) << "no frames directory";
}

INSTANTIATE_TEST_SUITE_P(
    Options, BadOptionTest,
    ::testing::Values(BadOption{"duration_negative", "--duration -1", "--duration"},
                      BadOption{"duration_zero", "--duration 0", "--duration"},
                      BadOption{"duration_nan", "--duration nan", "--duration"},
                      BadOption{"duration_minus_inf", "--duration -inf", "--duration"},
                      BadOption{"duration_text", "--duration 1s", "--duration"},
                      BadOption{"size_0x0", "--size 0x0 --frames DIR/frames", "--size"},
                      BadOption{"size_1x1", "--size 1x1 --frames DIR/frames", "--size"},
                      BadOption{"size_negative", "--size -1x-1 --frames DIR/frames", "--size"},
                      BadOption{"size_huge", "--size 100000x100000 --frames DIR/frames", "--size"},
                      BadOption{"fps_nan", "--fps nan --frames DIR/frames", "--fps"},
                      BadOption{"fps_1e9", "--fps 1e9 --frames DIR/frames", "--fps"},
                      BadOption{"too_many_frames", "--fps 1000 --duration 2000 --frames DIR/frames",
                                "--fps"},
                      BadOption{"video_no_directory", "--video DIR/none/x.mp4", "--video"},
                      BadOption{"video_is_a_directory", "--video DIR", "--video"}),
    [](const auto& info) { return std::string(info.param.name); });

// item 12: a full disk at the end: exit 1, the file named, no temporary and no final file left
TEST_F(ReliabilityTest, AFullDiskAtTheEndLeavesNothingAndNamesTheFile) {
  const fs::path mnt = dir_ / "small";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=64k") != 0)
    GTEST_SKIP() << "cannot mount a 64 KiB tmpfs here (needs root): " << std::strerror(errno);
  const fs::path out = mnt / "run";
  // robots.csv of the smoke scene is about 130 KB: the disk fills while the files are synced
  const CliResult r = RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find(out.string() + "/"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(".csv"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("No space left"), std::string::npos) << r.output;
  EXPECT_FALSE(AnyTemporary(out)) << "a temporary was left behind";
  EXPECT_TRUE(Visible(out).empty()) << "no file of a failed run under a final name";
  ::umount(mnt.c_str());
}

// item 14b: with monitor.check_every = k a penetration counts once per checked step
TEST_F(ReliabilityTest, CollisionStepsCountOncePerCheckedStep) {
  // large robots pressed into a small region: they touch while T-space distances stay above r
  const std::string crowd =
      " --quiet --no-robots-csv --set duration=0.4 --set robots.radius=0.45"
      " --set controller.r=0.05 --set controller.R=0.1"
      " --set 'region.rows.0.semi_axes=[0.3, 0.3]'";
  auto collision_steps = [&](int k) {
    const fs::path out = dir_ / ("k" + std::to_string(k));
    const CliResult r =
        RunCli("run " + Scene("smoke.yaml") + crowd +
               " --set monitor.check_every=" + std::to_string(k) + " --out " + out.string());
    EXPECT_NE(r.status, 2) << r.output;
    const std::string s = ReadFile(out / "summary.json");
    const size_t at = s.find("\"collision_steps\": ");
    EXPECT_NE(at, std::string::npos) << s;
    const size_t steps_at = s.find("\"steps\": ");
    return std::pair{std::stol(s.substr(at + 19)), std::stol(s.substr(steps_at + 9))};
  };
  const auto [every_step, steps1] = collision_steps(1);
  const auto [every_5th, steps5] = collision_steps(5);
  ASSERT_GT(every_step, 20) << "the scene must make robots touch for this test to mean anything";
  EXPECT_LE(every_5th, (steps5 + 4) / 5) << "counted more than once per checked step";
  EXPECT_GT(every_5th, 0);
  EXPECT_NEAR(static_cast<double>(every_5th), every_step / 5.0, 0.25 * every_step / 5.0 + 2);
  (void)steps1;
}

}  // namespace
