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
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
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

// an ASan build: GCC defines __SANITIZE_ADDRESS__, clang says so through __has_feature
#if defined(__SANITIZE_ADDRESS__)
#define REGIONTRACK_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define REGIONTRACK_TEST_ASAN 1
#endif
#endif

/// The command prefix that runs a study's ranks under `mpirun -np 2`. Under AddressSanitizer the
/// ranks (and only they: mpirun itself is not instrumented, every other process keeps its leak
/// check) run with LeakSanitizer off, every other ASan and UBSan check on: Open MPI leaves about
/// 116 kB allocated at exit in components it has already unloaded (the stacks end in
/// "<unknown module>"), so no suppression by library name can match them (README "Reliability").
/// The rest of ASAN_OPTIONS (log_path: reports still fail the stage) is kept; the last
/// `detect_leaks` wins.
std::string MpirunTwoRanks() {
  std::string prefix = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " +
                       std::string(REGIONTRACK_MPIRUN) + " -np 2 --oversubscribe";
#if defined(REGIONTRACK_TEST_ASAN)
  const char* options = std::getenv("ASAN_OPTIONS");
  std::string rank_options = options ? std::string(options) + ":" : std::string();
  rank_options += "detect_leaks=0";
  prefix += " -x 'ASAN_OPTIONS=" + rank_options + "'";
#endif
  return prefix;
}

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
  RunStudy(study, "mpi", "--jobs 1", MpirunTwoRanks());
  ExpectSameOutputs("single", "mpi");
  // rank 1 did part of the work
  EXPECT_GT(CountRows(ReadFile(dir_ / "mpi" / "timing.csv"), 3, "1"), 0u)
      << ReadFile(dir_ / "mpi" / "timing.csv");
}

// MPI is the module regiontrack_mpi.so, loaded only under mpirun: without it every rank exits 2
// naming the file, and nothing is written.
TEST_F(BatchCliTest, MpirunWithoutTheMpiModuleIsExit2NamingTheFile) {
  const std::string mpirun = REGIONTRACK_MPIRUN;
  if (mpirun.empty() || !fs::exists(mpirun)) GTEST_SKIP() << "no mpirun (or built without MPI)";
  const fs::path study = Write("study.yaml", SmallStudy(4, 1.0));
  const fs::path empty = dir_ / "no_modules", out = dir_ / "mpi";
  fs::create_directories(empty);
  const rt::test::CliResult r =
      rt::test::RunBinary("REGIONTRACK_MODULE_DIR=" + empty.string() +
                              " OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " +
                              mpirun + " -np 2 --oversubscribe " + REGIONTRACK_BINARY,
                          "batch " + study.string() + " --jobs 1 --quiet --out " + out.string());
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Exit code:    2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find((empty / "regiontrack_mpi.so").string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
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

// ---------------------------------------------------------------------------------------
// sweeps

/// A CSV file as rows of named fields (quoted fields may hold commas).
std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& path) {
  std::istringstream in(ReadFile(path));
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> fields(1);
    bool quoted = false;
    for (size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        fields.emplace_back();
      } else {
        fields.back() += c;
      }
    }
    if (header.empty()) {
      header = fields;
      continue;
    }
    std::map<std::string, std::string> row;
    for (size_t k = 0; k < header.size() && k < fields.size(); ++k) row[header[k]] = fields[k];
    rows.push_back(row);
  }
  return rows;
}

/// The smoke version of a sweep study: 2 cells (disturbance.bound) x `runs` draws x 3
/// controllers, one of them a variant with its own override.
std::string SweptStudy(int runs, double duration) {
  return "name: swept\nbase: " + Smoke() + "\nruns: " + std::to_string(runs) +
         "\nseed: 3\ncontrollers: [proposed, {name: proposed-ks5, controller: proposed, set: "
         "{controller.k_s: 5.0}}, conventional]\nset:\n  duration: " +
         std::to_string(duration) + R"(
parameters:
  disturbance.frequencies_hz: {uniform: [0.1, 1.0]}
  robots.mass: {scale_uniform: [0.5, 1.5]}
sweep:
  disturbance.bound: [0.1, 0.6]
)";
}

TEST_F(BatchCliTest, ASweepReportsPerCellAndPairsTheCells) {
  const fs::path study = Write("study.yaml", SweptStudy(2, 0.3));
  RunStudy(study, "o", "--jobs 2");
  EXPECT_EQ(CountLines(dir_ / "o" / "runs.csv"), 1u + 2 * 2 * 3);
  EXPECT_EQ(CountLines(dir_ / "o" / "robot_samples.csv"), 1u + 2 * 2 * 3);
  const std::string header = ReadFile(dir_ / "o" / "runs.csv").substr(0, 200);
  EXPECT_EQ(header.rfind("cell,disturbance.bound,run,seed,controller,status,", 0), 0u) << header;
  const auto rows = ReadCsv(dir_ / "o" / "runs.csv");
  ASSERT_EQ(rows.size(), 12u);
  // sorted by cell, run, controller (in the study's order)
  EXPECT_EQ(rows[0].at("cell"), "0");
  EXPECT_EQ(rows[0].at("disturbance.bound"), "0.1");
  EXPECT_EQ(rows[1].at("controller"), "proposed-ks5");
  EXPECT_EQ(rows[6].at("cell"), "1");
  EXPECT_EQ(rows[6].at("disturbance.bound"), "0.6");
  // draw k is the same draw in every cell and for every controller
  for (size_t i = 0; i < 6; ++i) {
    const auto& a = rows[i];
    const auto& b = rows[i + 6];
    EXPECT_EQ(a.at("run"), b.at("run"));
    EXPECT_EQ(a.at("controller"), b.at("controller"));
    for (const char* column : {"seed", "disturbance.frequencies_hz.0", "robots.mass.mean",
                               "robots.mass.min", "robots.mass.max"})
      EXPECT_EQ(a.at(column), b.at(column)) << column << " of row " << i;
    EXPECT_EQ(a.at("seed"), rows[i / 3 * 3].at("seed"));
  }
  // the variant's own override made a difference, the cells' values too
  EXPECT_NE(rows[0].at("peak_tau_norm"), rows[1].at("peak_tau_norm"));
  EXPECT_NE(rows[0].at("final_max_violation"), rows[6].at("final_max_violation"));

  const nlohmann::json summary = nlohmann::json::parse(ReadFile(dir_ / "o" / "summary.json"));
  EXPECT_EQ(summary.at("controllers"),
            (nlohmann::json{"proposed", "proposed-ks5", "conventional"}));
  EXPECT_EQ(summary.at("controller_variants").at(1).at("set").at(0), "controller.k_s=5.0");
  EXPECT_EQ(summary.at("sweep").at(0).at("key"), "disturbance.bound");
  EXPECT_FALSE(summary.contains("per_controller"));
  ASSERT_EQ(summary.at("cells").size(), 2u);
  for (size_t cell = 0; cell < 2; ++cell) {
    const nlohmann::json& c = summary.at("cells").at(cell);
    EXPECT_EQ(c.at("cell"), cell);
    EXPECT_EQ(c.at("values").at("disturbance.bound"), cell == 0 ? 0.1 : 0.6);
    for (const char* controller : {"proposed", "proposed-ks5", "conventional"}) {
      const nlohmann::json& entry = c.at("per_controller").at(controller);
      EXPECT_EQ(entry.at("runs"), 2);
      size_t counted = 0;
      for (const auto& [status, n] : entry.at("status").items()) counted += n.get<size_t>();
      EXPECT_EQ(counted, 2u);
      size_t successes = 0;
      for (size_t r = 0; r < 6; ++r) {
        const auto& row = rows[cell * 6 + r];
        successes += row.at("controller") == controller && row.at("status") == "success";
      }
      EXPECT_EQ(entry.at("successes"), successes) << controller << " in cell " << cell;
    }
    EXPECT_EQ(c.at("paired").size(), 3u);
  }
}

TEST_F(BatchCliTest, DryRunPrintsTheCellsAndCountsAndWritesNothing) {
  const fs::path study = Write("study.yaml", SweptStudy(2, 0.3));
  const fs::path out = dir_ / "never";
  Result r = RunCli("batch " + study.string() + " --dry-run --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("cell 0: disturbance.bound = 0.1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cell 1: disturbance.bound = 0.6"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2 cell(s) x 2 run(s) x 3 controller(s) = 12 simulations"),
            std::string::npos)
      << r.output;
  r = RunCli("batch " + study.string() + " --dry-run --runs 50 --out " + out.string());
  EXPECT_NE(r.output.find("2 cell(s) x 50 run(s) x 3 controller(s) = 300 simulations"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out));
  // without a sweep: one cell
  r = RunCli("batch " + Write("plain.yaml", SmallStudy(4, 0.3)).string() + " --dry-run --out " +
             out.string());
  EXPECT_NE(r.output.find("1 cell(s) x 4 run(s) x 2 controller(s) = 8 simulations"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(fs::path("runs") / "study-swept"));
}

TEST_F(BatchCliTest, ASweptStudyResumesToIdenticalOutputs) {
  const fs::path study = Write("study.yaml", SweptStudy(3, 0.3));
  RunStudy(study, "whole", "--jobs 2");
  RunStudy(study, "jobs1", "--jobs 1");
  ExpectSameOutputs("whole", "jobs1");
  // grown from one draw per cell
  RunStudy(study, "grown", "--jobs 2 --runs 1");
  EXPECT_EQ(CountLines(dir_ / "grown" / "runs.csv"), 1u + 2 * 1 * 3);
  RunStudy(study, "grown", "--jobs 1 --resume");
  ExpectSameOutputs("whole", "grown");
  // a journal cut after 7 of 18 records and in the middle of the 8th, as by a SIGKILL
  const std::string journal = ReadFile(dir_ / "whole" / "journal.jsonl");
  size_t end = 0;
  for (int line = 0; line < 1 + 7; ++line) end = journal.find('\n', end) + 1;
  fs::create_directories(dir_ / "cut");
  std::ofstream(dir_ / "cut" / "journal.jsonl", std::ios::binary) << journal.substr(0, end + 40);
  RunStudy(study, "cut", "--jobs 2 --resume");
  ExpectSameOutputs("whole", "cut");
  EXPECT_EQ(CountLines(dir_ / "cut" / "journal.jsonl"), 1u + 2 * 3 * 3);
  // a different sweep is a different study
  std::string other = SweptStudy(3, 0.3);
  other.replace(other.find("[0.1, 0.6]"), 10, "[0.1, 0.7]");
  const Result r = RunCli("batch " + Write("other.yaml", other).string() + " --resume --out " +
                          (dir_ / "whole").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("different study"), std::string::npos) << r.output;
}

TEST_F(BatchCliTest, ASweptStudyUnderMpirunGivesTheSameOutputs) {
  const std::string mpirun = REGIONTRACK_MPIRUN;
  if (mpirun.empty() || !fs::exists(mpirun)) GTEST_SKIP() << "no mpirun (or built without MPI)";
  const fs::path study = Write("study.yaml", SweptStudy(4, 0.3));
  RunStudy(study, "single", "--jobs 1");
  RunStudy(study, "mpi", "--jobs 1", MpirunTwoRanks());
  ExpectSameOutputs("single", "mpi");
  EXPECT_EQ(CountLines(dir_ / "mpi" / "runs.csv"), 1u + 2 * 4 * 3);
}

TEST_F(BatchCliTest, BadSweepsExit2NamingLineAndKey) {
  const std::string head = "base: " + Smoke() + "\nruns: 2\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {head + "sweep:\n  controller.kgg: [1.0, 2.0]\n",
       "bad.yaml:4:3: sweep.controller.kgg: unknown key (did you mean k_g?)"},
      {head + "sweep:\n  controller.k_s: []\n", "bad.yaml:4:19: sweep.controller.k_s: is an empty"},
      {head + "sweep:\n  controller.k_s: [2.0, 0.0]\n",
       "bad.yaml:4:25: sweep.controller.k_s.1: k_s must be positive"},
      {head + "parameters:\n  controller.k_s: {uniform: [1, 2]}\nsweep:\n  controller.k_s: [1.0]\n",
       "bad.yaml:6:3: sweep.controller.k_s: overlaps with parameters.controller.k_s"},
      {head + "controllers: [{name: aw, controller: proposed, set: {controller.k_s: -1.0}}]\n",
       "bad.yaml:3:70: controllers.0.set.controller.k_s: k_s must be positive"},
  };
  for (const auto& [yaml, message] : cases) {
    Write("bad.yaml", yaml);
    const fs::path out = dir_ / "never";
    for (const char* extra : {"", " --dry-run"}) {
      const Result r =
          RunCli("batch bad.yaml --out " + out.string() + extra, "cd " + dir_.string() + " &&");
      EXPECT_EQ(r.status, 2) << r.output;
      EXPECT_NE(r.output.find(message), std::string::npos) << r.output << "\nexpected: " << message;
      EXPECT_FALSE(fs::exists(out)) << "something was written for:\n" << yaml;
    }
  }
}

TEST_F(BatchCliTest, TheHeadlineStudyInSmall) {
  // saturation2d on 2 cells x 2 draws for 0.5 s
  const std::string paper2d = std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml";
  std::string text =
      ReadFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/studies/saturation2d.yaml");
  text.replace(text.find("base: ../paper2d.yaml"), 21, "base: " + paper2d);
  text.replace(text.find("runs: 50"), 8, "runs: 2");
  text.replace(text.find("duration: 60.0"), 14, "duration: 0.5");
  const size_t list = text.find("robots.max_force: [");
  text.replace(list, text.find(']', list) + 1 - list, "robots.max_force: [5.0, null]");
  const fs::path study = Write("saturation.yaml", text);
  const Result dry = RunCli("batch " + study.string() + " --dry-run");
  EXPECT_NE(dry.output.find("2 cell(s) x 2 run(s) x 3 controller(s) = 12 simulations"),
            std::string::npos)
      << dry.output;
  RunStudy(study, "o", "--jobs 2");
  const auto rows = ReadCsv(dir_ / "o" / "runs.csv");
  ASSERT_EQ(rows.size(), 12u);
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("robots.max_force"), row.at("cell") == "0" ? "5.0" : "null");
    ASSERT_TRUE(row.count("peak_tau_applied")) << "runs.csv has no peak_tau_applied column";
    ASSERT_FALSE(row.at("peak_tau_applied").empty()) << row.at("controller");
    // the clip is exact: what the plant received never exceeds the limit, not by an ulp
    if (row.at("cell") == "0") {
      EXPECT_LE(std::stod(row.at("peak_tau_applied")), 5.0) << row.at("controller");
    }
  }
}

}  // namespace
