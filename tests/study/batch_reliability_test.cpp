// Issue 8, the run-time half, through `regiontrack batch`: a locked study directory (item 3),
// bounded run counts and jobs without per-run memory before running (item 10), journal
// records verified against the study (item 13), and the manifest of a study directory.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "app/common/output_writer.h"
#include "tests/cli_util.h"

namespace {

namespace fs = std::filesystem;
using rt::test::CliResult;
using rt::test::ReadFile;

CliResult RunCli(const std::string& args, const std::string& env = "") {
  return rt::test::RunBinary(REGIONTRACK_BINARY, args, env);
}

std::string Smoke() { return std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/smoke.yaml"; }

std::string Study(int64_t runs, int seed) {
  return "name: tiny\nbase: " + Smoke() + "\nruns: " + std::to_string(runs) +
         "\nseed: " + std::to_string(seed) +
         "\ncontrollers: [proposed]\nset:\n  duration: 0.1\nparameters:\n"
         "  disturbance.bound: {uniform: [0.0, 0.6]}\n";
}

class BatchReliabilityTest : public rt::test::TempDirTest {
 protected:
  BatchReliabilityTest() : TempDirTest("regiontrack_batch_rel_") {}
  fs::path Out(const std::string& name) const { return dir_ / name; }
  std::vector<std::string> Lines(const fs::path& path) {
    std::vector<std::string> lines;
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }
  void WriteLines(const fs::path& path, const std::vector<std::string>& lines) {
    std::ofstream out(path, std::ios::trunc);
    for (const std::string& l : lines) out << l << "\n";
  }
};

// item 3: two batches into one directory: the second is refused, naming the holder
TEST_F(BatchReliabilityTest, ASecondBatchIntoALockedDirectoryIsRefused) {
  const fs::path study = Write("s.yaml", Study(2, 1));
  const rt::DirectoryLock held(Out("o"));
  const CliResult r =
      RunCli("batch " + study.string() + " --quiet --resume --out " + Out("o").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("pid " + std::to_string(::getpid())), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Out("o") / "journal.jsonl"));
}

TEST_F(BatchReliabilityTest, AStudyDirectoryHasAManifestAndChecksOk) {
  const fs::path study = Write("s.yaml", Study(2, 1));
  const CliResult r = RunCli("batch " + study.string() + " --quiet --out " + Out("o").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const CliResult c = RunCli("check " + Out("o").string());
  EXPECT_EQ(c.status, 0) << c.output;
  const std::string manifest = ReadFile(Out("o") / "manifest.json");
  for (const char* f : {"runs.csv", "summary.json", "timing.csv", "journal.jsonl"})
    EXPECT_NE(manifest.find(f), std::string::npos) << f;
}

// item 10: run counts and jobs are bounded, exit 2, nothing written
TEST_F(BatchReliabilityTest, RunsAndJobsAreBounded) {
  const fs::path study = Write("s.yaml", Study(2, 1));
  for (const char* args : {"--runs 9223372036854775807", "--runs 0", "--runs -5", "--runs 1e3",
                           "--jobs 100000", "--jobs 0", "--jobs -1"}) {
    const CliResult r =
        RunCli("batch " + study.string() + " --quiet " + args + " --out " + Out("o").string());
    EXPECT_EQ(r.status, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(std::string(args).substr(0, 6) + ":"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(Out("o"))) << args;
  }
}

// item 10: a study of 1e7 runs (1e9 is refused at load by its memory estimate) starts simulating at
// once in 3 GB of address space: no per-run memory before running (it used to allocate 8 bytes per
// run)
TEST_F(BatchReliabilityTest, AHugeStudyAllocatesNothingPerRunBeforeRunning) {
  // a sanitizer build: GCC defines __SANITIZE_*__, clang says so through __has_feature
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define REGIONTRACK_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define REGIONTRACK_TEST_SANITIZED 1
#endif
#endif
#if defined(REGIONTRACK_TEST_SANITIZED)
  GTEST_SKIP() << "ulimit -v does not apply under a sanitizer's shadow memory";
#endif
  const fs::path study = Write("s.yaml", Study(10000000, 1));
  const CliResult r =
      RunCli("batch " + study.string() + " --quiet --jobs 1 --out " + Out("o").string(),
             "ulimit -v 3000000; timeout -s KILL 10");
  EXPECT_NE(r.status, 1) << "an error (out of memory?): " << r.output;
  const std::vector<std::string> lines = Lines(Out("o") / "journal.jsonl");
  EXPECT_GE(lines.size(), 2u) << "no simulation finished within 10 s: " << r.output;
}

// item 13: a record of another study spliced in, or a record with an edited run index, is
// refused naming the journal line
TEST_F(BatchReliabilityTest, JournalRecordsAreVerifiedAgainstTheStudy) {
  const fs::path a = Write("a.yaml", Study(3, 1)), b = Write("b.yaml", Study(3, 2));
  // one job: the journal lines are in run order
  ASSERT_EQ(RunCli("batch " + a.string() + " --quiet --jobs 1 --out " + Out("a").string()).status,
            0);
  ASSERT_EQ(RunCli("batch " + b.string() + " --quiet --jobs 1 --out " + Out("b").string()).status,
            0);
  const std::vector<std::string> ja = Lines(Out("a") / "journal.jsonl");
  const std::vector<std::string> jb = Lines(Out("b") / "journal.jsonl");
  ASSERT_EQ(ja.size(), 4u);
  ASSERT_EQ(jb.size(), 4u);
  EXPECT_EQ(RunCli("batch " + a.string() + " --quiet --resume --out " + Out("a").string()).status,
            0)
      << "an untouched journal resumes";

  // another study's record of run 2 under study a's header, in place of a's own
  std::vector<std::string> spliced = ja;
  spliced[3] = jb[3];
  WriteLines(Out("a") / "journal.jsonl", spliced);
  CliResult r = RunCli("batch " + a.string() + " --quiet --resume --out " + Out("a").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("journal.jsonl:4:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("seed"), std::string::npos) << r.output;

  // a's own record of run 0 with its run index edited to 1
  std::vector<std::string> edited = ja;
  const size_t at = edited[1].find("\"run\":0");
  ASSERT_NE(at, std::string::npos) << edited[1];
  edited[1].replace(at, 7, "\"run\":1");
  WriteLines(Out("a") / "journal.jsonl", edited);
  r = RunCli("batch " + a.string() + " --quiet --resume --out " + Out("a").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("journal.jsonl:2:"), std::string::npos) << r.output;
}

}  // namespace
