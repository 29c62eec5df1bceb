// `regiontrack batch` end to end: results independent of --jobs and of MPI ranks, a study
// killed with SIGKILL and resumed equals an uninterrupted one, failed draws are rows, and bad
// study files exit 2 naming the line and the key, with nothing written.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/cli_util.h"

namespace {

namespace fs = std::filesystem;

using Result = rt::test::CliResult;
using rt::test::ReadFile;

Result RunCli(const std::string& args, const std::string& env = "") {
  return rt::test::RunBinary(REGIONTRACK_BINARY, args, env);
}

size_t CountLines(const fs::path& path) {
  const std::string text = ReadFile(path);
  return static_cast<size_t>(std::count(text.begin(), text.end(), '\n'));
}

/// The rows of a CSV file whose `column` (0-based) equals `value`.
size_t CountRows(const std::string& csv, size_t column, const std::string& value) {
  std::istringstream in(csv);
  std::string line;
  size_t count = 0;
  while (std::getline(in, line)) {
    size_t begin = 0;
    for (size_t c = 0; c < column && begin != std::string::npos; ++c) {
      begin = line.find(',', begin);
      if (begin != std::string::npos) ++begin;
    }
    if (begin == std::string::npos) continue;
    count += line.compare(begin, line.find(',', begin) - begin, value) == 0;
  }
  return count;
}

std::string Smoke() { return std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/smoke.yaml"; }

/// A small study on the smoke scene: every kind of parameter, per-robot ones included.
std::string SmallStudy(int runs, double duration) {
  return "name: small\nbase: " + Smoke() + "\nruns: " + std::to_string(runs) +
         "\nseed: 11\ncontrollers: [proposed, conventional]\nset:\n  duration: " +
         std::to_string(duration) + R"(
parameters:
  disturbance.bound: {uniform: [0.0, 0.6]}
  disturbance.frequencies_hz: {log_normal: {mu: -1.0, sigma: 0.5}}
  robots.mass: {scale_uniform: [0.5, 1.5]}
  robots.damping: {scale_truncated_normal: {mean: 1.0, std: 0.3, min: 0.5, max: 1.5}}
  controller.k_g: {choice: [4.0, 8.0]}
  robots.layout.jitter: {uniform: [0.0, 0.05]}
)";
}

class BatchCliTest : public rt::test::TempDirTest {
 protected:
  BatchCliTest() : TempDirTest("regiontrack_batch_") {}
  /// Runs a study into dir_/out; expects success.
  void RunStudy(const fs::path& study, const std::string& out, const std::string& args = "",
                const std::string& env = "") {
    const Result r = RunCli(
        "batch " + study.string() + " --quiet --out " + (dir_ / out).string() + " " + args, env);
    ASSERT_EQ(r.status, 0) << r.output;
  }
  void ExpectSameOutputs(const std::string& a, const std::string& b) {
    for (const char* file : {"runs.csv", "summary.json", "robot_samples.csv"}) {
      const std::string ta = ReadFile(dir_ / a / file), tb = ReadFile(dir_ / b / file);
      EXPECT_FALSE(ta.empty()) << a << "/" << file;
      EXPECT_EQ(ta, tb) << file << " differs between " << a << " and " << b;
    }
  }
};

TEST_F(BatchCliTest, WritesEveryOutput) {
  const fs::path study = Write("study.yaml", SmallStudy(4, 0.3));
  const Result r = RunCli("batch " + study.string() + " --jobs 1 --out " + (dir_ / "o").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("paired peak |tau| proposed - conventional"), std::string::npos)
      << r.output;
  for (const char* f :
       {"journal.jsonl", "runs.csv", "summary.json", "robot_samples.csv", "timing.csv"})
    EXPECT_TRUE(fs::exists(dir_ / "o" / f)) << f;
  for (const auto& entry : fs::directory_iterator(dir_ / "o"))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos);
  EXPECT_EQ(CountLines(dir_ / "o" / "runs.csv"), 1u + 4 * 2);
  EXPECT_EQ(CountLines(dir_ / "o" / "robot_samples.csv"), 1u + 4 * 3);
  const std::string header = ReadFile(dir_ / "o" / "runs.csv").substr(0, 400);
  EXPECT_EQ(header.rfind("run,seed,controller,status,disturbance.bound,", 0), 0u) << header;
  EXPECT_NE(header.find("robots.mass.mean,robots.mass.min,robots.mass.max"), std::string::npos);
  // no wall-clock field in runs.csv: it is reproducible
  EXPECT_EQ(ReadFile(dir_ / "o" / "runs.csv").find("wall_seconds"), std::string::npos);
  EXPECT_NE(ReadFile(dir_ / "o" / "timing.csv").find("wall_seconds"), std::string::npos);
  const std::string summary = ReadFile(dir_ / "o" / "summary.json");
  for (const char* key : {"\"success_rate\"", "\"peak_tau_norm\"", "\"time_all_inside\"",
                          "\"min_sep_T\"", "\"min_clearance_world\"", "\"final_max_violation\"",
                          "\"p5\"", "\"p50\"", "\"p95\"", "\"ci95\"", "\"paired\""})
    EXPECT_NE(summary.find(key), std::string::npos) << key;
}

TEST_F(BatchCliTest, JobsOneAndTwoGiveIdenticalOutputs) {
  const fs::path study = Write("study.yaml", SmallStudy(8, 0.5));
  RunStudy(study, "jobs1", "--jobs 1");
  RunStudy(study, "jobs2", "--jobs 2");
  ExpectSameOutputs("jobs1", "jobs2");
}

TEST_F(BatchCliTest, MpirunGivesTheSameOutputsAsOneProcess) {
  const std::string mpirun = REGIONTRACK_MPIRUN;
  if (mpirun.empty() || !fs::exists(mpirun)) GTEST_SKIP() << "no mpirun (or built without MPI)";
  const fs::path study = Write("study.yaml", SmallStudy(24, 1.0));
  RunStudy(study, "single", "--jobs 1");
  const std::string env = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " + mpirun +
                          " -np 2 --oversubscribe";
  RunStudy(study, "mpi", "--jobs 1", env);
  ExpectSameOutputs("single", "mpi");
  // rank 1 did part of the work
  EXPECT_GT(CountRows(ReadFile(dir_ / "mpi" / "timing.csv"), 3, "1"), 0u)
      << ReadFile(dir_ / "mpi" / "timing.csv");
}

TEST_F(BatchCliTest, KilledAndResumedEqualsUninterrupted) {
  const int runs = 40;
  const fs::path study = Write("study.yaml", SmallStudy(runs, 2.0));
  RunStudy(study, "whole", "--jobs 2");

  // start the same study and SIGKILL it once a few simulations are in the journal
  const fs::path out = dir_ / "killed";
  const fs::path journal = out / "journal.jsonl";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    ::execl(REGIONTRACK_BINARY, REGIONTRACK_BINARY, "batch", study.c_str(), "--jobs", "2",
            "--quiet", "--out", out.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (CountLines(journal) < 1 + 12 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the study ended before it was killed";
  const size_t lines = CountLines(journal);
  ASSERT_GE(lines, 1u + 12);
  ASSERT_LT(lines, 1u + 2 * runs) << "the study finished before the kill";
  EXPECT_FALSE(fs::exists(out / "runs.csv"));
  // as if the kill had also cut a write short
  std::ofstream(journal, std::ios::app) << R"({"run":39,"controller":"proposed","seed":12)";

  const Result resumed =
      RunCli("batch " + study.string() + " --jobs 1 --resume --out " + out.string());
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("cut off an unfinished last line"), std::string::npos)
      << resumed.output;
  ExpectSameOutputs("whole", "killed");
  EXPECT_EQ(CountLines(journal), 1u + 2 * runs);

  // resuming a finished study runs nothing and writes the same files again
  RunStudy(study, "killed", "--resume");
  ExpectSameOutputs("whole", "killed");
  EXPECT_EQ(CountLines(journal), 1u + 2 * runs);
}

TEST_F(BatchCliTest, ResumeExtendsAStudyToMoreRuns) {
  const fs::path study = Write("study.yaml", SmallStudy(6, 0.3));
  RunStudy(study, "whole", "--jobs 2");
  RunStudy(study, "grown", "--jobs 2 --runs 3");
  RunStudy(study, "grown", "--jobs 1 --resume");
  ExpectSameOutputs("whole", "grown");
}

TEST_F(BatchCliTest, RefusesToMixStudies) {
  const fs::path study = Write("study.yaml", SmallStudy(2, 0.2));
  RunStudy(study, "o");
  const std::string before = ReadFile(dir_ / "o" / "runs.csv");
  // the directory already holds a journal
  Result r = RunCli("batch " + study.string() + " --out " + (dir_ / "o").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("pass --resume"), std::string::npos) << r.output;
  // a different study (another master seed)
  std::string other = SmallStudy(2, 0.2);
  other.replace(other.find("seed: 11"), 8, "seed: 12");
  const fs::path changed = Write("changed.yaml", other);
  r = RunCli("batch " + changed.string() + " --resume --out " + (dir_ / "o").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("different study"), std::string::npos) << r.output;
  EXPECT_EQ(ReadFile(dir_ / "o" / "runs.csv"), before);
}

TEST_F(BatchCliTest, FailedDrawsAreRowsAndTheStudyFinishes) {
  // k_s = 1e6 diverges at dt = 1 ms; a negative radius is an invalid scene
  const fs::path study = Write("study.yaml", "base: " + Smoke() + R"(
runs: 8
seed: 5
set: {duration: 0.3}
parameters:
  controller.k_s: {choice: [10.0, 1.0e6]}
  robots.radius: {choice: {values: [0.1, -1.0], weights: [3, 1]}}
)");
  const Result r = RunCli("batch " + study.string() + " --jobs 2 --out " + (dir_ / "o").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string csv = ReadFile(dir_ / "o" / "runs.csv");
  EXPECT_EQ(CountLines(dir_ / "o" / "runs.csv"), 1u + 8 * 2);
  EXPECT_GT(CountRows(csv, 3, "stopped"), 0u) << csv;
  EXPECT_GT(CountRows(csv, 3, "invalid"), 0u) << csv;
  EXPECT_GT(CountRows(csv, 3, "failure") + CountRows(csv, 3, "success"), 0u) << csv;
  EXPECT_NE(csv.find("stopped: robot"), std::string::npos) << csv;
  EXPECT_NE(csv.find("invalid sampled scene: --set robots.radius=-1.0"), std::string::npos) << csv;
  const std::string summary = ReadFile(dir_ / "o" / "summary.json");
  EXPECT_NE(summary.find("\"stopped\": "), std::string::npos);
}

TEST_F(BatchCliTest, BadStudyFilesExit2NamingLineAndKey) {
  const std::string base = "base: " + Smoke() + "\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {base + "runz: 3\n", "bad.yaml:2:1: runz: unknown key (did you mean runs?)"},
      {base + "runs: 3\nparameters:\n  controller.kg: {uniform: [1, 2]}\n",
       "bad.yaml:4:3: parameters.controller.kg: unknown key (did you mean k_g?)"},
      {base + "runs: 3\nparameters:\n  disturbance.bound: {uniform: [2, 1]}\n",
       "bad.yaml:4:32: parameters.disturbance.bound.uniform: needs lo <= hi"},
      {base + "runs: 3\nset:\n  duration: -1\n", "bad.yaml:4:13: set.duration: must be > 0"},
      {"base: missing.yaml\nruns: 3\n", "bad.yaml:1:7: base: cannot open the base scene"},
      {base + "runs: [3]\n", "bad.yaml:2:7: runs: expected an integer"},
  };
  for (const auto& [yaml, message] : cases) {
    const fs::path study = Write("bad.yaml", yaml);
    const fs::path out = dir_ / "never";
    const Result r = RunCli("batch bad.yaml --out " + out.string(), "cd " + dir_.string() + " &&");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output << "\nexpected: " << message;
    EXPECT_FALSE(fs::exists(out)) << "something was written for:\n" << yaml;
  }
  EXPECT_EQ(RunCli("batch " + (dir_ / "nope.yaml").string()).status, 2);
  EXPECT_EQ(RunCli("batch " + Write("s.yaml", base + "runs: 1\n").string() + " --jobs 0").status,
            2);
}

}  // namespace
