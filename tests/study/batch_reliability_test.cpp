// The reliability of `regiontrack batch` end to end: a locked study directory,
// bounded run counts and jobs without per-run memory before running, journal
// records verified against the study, and the manifest of a study directory.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "app/common/output_writer.h"
#include "app/study/batch.h"
#include "app/study/journal.h"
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

/// A study sweeping two million values.
std::string MillionsSweep() {
  std::string text = "base: " + Smoke() + "\nruns: 1\nsweep:\n  duration: [";
  for (int k = 0; k < 2000000; ++k) {
    text += k ? ", " : "";
    text += std::to_string(k + 1);
  }
  return text + "]\n";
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

// two batches into one directory: the second is refused, naming the holder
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

// a study never goes into a run's directory (nor a run into a study's: tests/app/reliability_test)
TEST_F(BatchReliabilityTest, ABatchIntoARunDirectoryIsRefused) {
  const std::string out = Out("run").string();
  ASSERT_EQ(RunCli("run " + Smoke() + " --quiet --duration 0.1 --out " + out).status, 0);
  const std::string before = ReadFile(Out("run") / "manifest.json");
  const fs::path study = Write("s.yaml", Study(2, 1));
  const CliResult r = RunCli("batch " + study.string() + " --quiet --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("holds a run"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Out("run") / "journal.jsonl"));
  EXPECT_EQ(ReadFile(Out("run") / "manifest.json"), before);
  EXPECT_EQ(RunCli("check " + out).status, 0);
}

// `check` reads a study's journal record by record: an edited record is found even when the
// manifest has been made to agree with the edited file
TEST_F(BatchReliabilityTest, CheckVerifiesTheJournalsRecordsNotOnlyItsDigest) {
  const fs::path study = Write("s.yaml", Study(2, 1));
  const std::string out = Out("o").string();
  ASSERT_EQ(RunCli("batch " + study.string() + " --quiet --jobs 1 --out " + out).status, 0);
  const fs::path journal = Out("o") / "journal.jsonl";
  std::vector<std::string> lines = Lines(journal);
  ASSERT_EQ(lines.size(), 3u);
  lines[2] =
      std::regex_replace(lines[2], std::regex("\"status\":\"[a-z]+\""), "\"status\":\"banana\"");
  WriteLines(journal, lines);
  const rt::FileDigest edited = rt::DigestFile(journal);
  const fs::path manifest = Out("o") / "manifest.json";
  const std::string listed = ReadFile(manifest);
  std::smatch entry;  // the journal's size and SHA-256 in the manifest, made to agree
  ASSERT_TRUE(std::regex_search(listed, entry,
                                std::regex("(\"name\":\\s*\"journal\\.jsonl\",\\s*\"size\":\\s*)"
                                           "[0-9]+(,\\s*\"sha256\":\\s*\")[0-9a-f]+")))
      << listed;
  const std::string agreeing = entry.prefix().str() + entry[1].str() + std::to_string(edited.size) +
                               entry[2].str() + edited.sha256 + entry.suffix().str();
  ASSERT_NE(agreeing, ReadFile(manifest)) << "the manifest's journal entry was not found";
  std::ofstream(manifest, std::ios::trunc) << agreeing;
  const CliResult c = RunCli("check " + out);
  EXPECT_EQ(c.status, 1) << c.output;
  EXPECT_NE(c.output.find("mixed"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("journal.jsonl:3:"), std::string::npos) << c.output;
}

// run counts and jobs are bounded, exit 2, nothing written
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

// a study of 1e7 runs (1e9 is refused at load by its memory estimate) starts simulating at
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

// a record of another study spliced in, or a record with an edited run index, is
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

// A sweep list's length is bounded before its values are read: two million values are refused
// at once, naming the list (it used to compare every value with every other, then abort)
TEST_F(BatchReliabilityTest, ASweepOfMillionsOfValuesIsRefusedAtLoad) {
  const fs::path study = Write("s.yaml", MillionsSweep());
  const CliResult r = RunCli("batch " + study.string() + " --dry-run --out " + Out("o").string(),
                             "timeout -s KILL 120");
  EXPECT_EQ(r.status, 2) << r.output.substr(0, 2000);
  EXPECT_NE(r.output.find("s.yaml:4:13: sweep.duration: has 2000000 values, more than the "
                          "100000 cells a sweep may have"),
            std::string::npos)
      << r.output.substr(0, 2000);
  EXPECT_FALSE(fs::exists(Out("o")));
}

// So is one swept value that is a list of two million entries (each cell's scene would read
// it as an override: it used to take tens of GB)
TEST_F(BatchReliabilityTest, ASweptValueOfMillionsOfEntriesIsRefusedAtLoad) {
  std::string text = "base: " + Smoke() + "\nruns: 1\nsweep:\n  controller.k_g: [[";
  for (int k = 0; k < 2000000; ++k) text += k ? ", 1" : "1";
  const fs::path study = Write("s.yaml", text + "]]\n");
  // the address-space limit only guards the machine should the bound regress (without it the
  // list took 24 GB); a sanitizer's shadow memory cannot run under it, so there the bound alone
#if defined(REGIONTRACK_TEST_SANITIZED)
  const std::string limit = "timeout -s KILL 120";
#else
  const std::string limit = "ulimit -v 4000000; timeout -s KILL 120";
#endif
  const CliResult r =
      RunCli("batch " + study.string() + " --dry-run --out " + Out("o").string(), limit);
  EXPECT_EQ(r.status, 2) << r.output.substr(0, 2000);
  EXPECT_NE(r.output.find("s.yaml:4:20: sweep.controller.k_g.0: a value of more than 10000 "
                          "entries"),
            std::string::npos)
      << r.output.substr(0, 2000);
  EXPECT_FALSE(fs::exists(Out("o")));
}

// Memory running out anywhere in a study (here while the study file is parsed, under a 250 MB
// address space) is a message and status 1, never an abort
TEST_F(BatchReliabilityTest, OutOfMemoryIsAnErrorWithStatus1NotAnAbort) {
#if defined(REGIONTRACK_TEST_SANITIZED)
  GTEST_SKIP() << "ulimit -v does not apply under a sanitizer's shadow memory";
#endif
  const fs::path study = Write("s.yaml", MillionsSweep());
  const CliResult r = RunCli("batch " + study.string() + " --quiet --out " + Out("o").string(),
                             "ulimit -v 250000; timeout -s KILL 120");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("error: out of memory (std::bad_alloc)"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Out("o") / "journal.jsonl"));
}

// A base scene whose mesh is /dev/zero: whatever the scene loader makes of it (a bad input,
// or memory running out under a 1 GB address space) is a message and status 2 or 1, never an
// abort, and nothing is written
TEST_F(BatchReliabilityTest, AMeshThatIsADeviceIsAnErrorNotAnAbort) {
#if defined(REGIONTRACK_TEST_SANITIZED)
  GTEST_SKIP() << "ulimit -v does not apply under a sanitizer's shadow memory";
#endif
  std::string scene = ReadFile(fs::path(REGIONTRACK_SOURCE_DIR) / "scenes" / "gate3d.yaml");
  const size_t at = scene.find("file: meshes/rock.obj");
  ASSERT_NE(at, std::string::npos);
  scene.replace(at, 21, "file: /dev/zero");
  Write("gate3d.yaml", scene);
  const fs::path study = Write("s.yaml", "base: gate3d.yaml\nruns: 1\n");
  for (const char* extra : {"", " --dry-run"}) {
    const CliResult r =
        RunCli("batch " + study.string() + extra + " --quiet --out " + Out("o").string(),
               "ulimit -v 1000000; timeout -s KILL 120");
    EXPECT_TRUE(r.status == 1 || r.status == 2) << r.status << ": " << r.output;
    EXPECT_NE(r.output.find("error: "), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(Out("o") / "journal.jsonl"));
  }
}

// What an allocation failure says (the last resort of `batch`, status 1)
TEST(BatchExceptionText, AllocationFailuresSaySoInWords) {
  EXPECT_EQ(rt::ExceptionText(std::bad_alloc()), "out of memory (std::bad_alloc)");
  EXPECT_NE(rt::ExceptionText(std::length_error("vector::reserve")).find("std::length_error"),
            std::string::npos);
  EXPECT_EQ(rt::ExceptionText(std::runtime_error("disk full")), "disk full");
}

// Every hand edit of a finished study's journal is refused by --resume naming the line
// (checksums, typed fields, the study's draws, one record per simulation), and `check` then
// reports the directory as not ok
TEST_F(BatchReliabilityTest, EveryHandEditOfTheJournalIsRefusedNamingItsLine) {
  const fs::path study = Write("s.yaml", Study(2, 1) + "sweep:\n  robots.max_force: [5, 10]\n");
  const std::string out = Out("o").string();
  ASSERT_EQ(RunCli("batch " + study.string() + " --quiet --jobs 1 --out " + out).status, 0);
  const fs::path journal = Out("o") / "journal.jsonl";
  const std::vector<std::string> good = Lines(journal);
  ASSERT_EQ(good.size(), 5u);  // header, 2 runs x 2 cells
  ASSERT_EQ(RunCli("check " + out).status, 0);

  auto replaced = [](std::string line, const std::string& pattern, const std::string& with) {
    std::smatch m;
    EXPECT_TRUE(std::regex_search(line, m, std::regex(pattern))) << pattern << " in " << line;
    return m.empty() ? line : m.prefix().str() + with + m.suffix().str();
  };
  auto reseal = [](const std::string& line, const std::function<void(rt::TaskRecord&)>& edit) {
    std::optional<rt::TaskRecord> r = rt::ParseRecordLine(line);
    EXPECT_TRUE(r) << line;
    if (!r) return line;
    edit(*r);
    std::string sealed = rt::RecordLine(*r);
    sealed.pop_back();
    return sealed;
  };
  struct Edit {
    std::string what;
    std::vector<std::string> lines;
    int line;  // the journal line named
  };
  std::vector<Edit> edits;
  auto edit = [&](const std::string& what, int line, std::vector<std::string> lines) {
    edits.push_back(Edit{what, std::move(lines), line});
  };
  std::vector<std::string> j = good;
  j[1] = replaced(j[1], "\"peak_tau_norm\":[-0-9.e]+", "\"peak_tau_norm\":1.0");
  edit("a changed summary value", 2, j);
  j = good;
  j[1] = replaced(j[1], "\"cell\":0", "\"cell\":1");
  j[2] = replaced(j[2], "\"cell\":1", "\"cell\":0");
  edit("swapped cell indices", 2, j);
  j = good;
  j.insert(j.begin() + 1, replaced(good[3], "\"final_n_inside\":[0-9]+", "\"final_n_inside\":3"));
  edit("an earlier conflicting duplicate", 2, j);
  j = good;
  j.insert(j.begin() + 1, good[3]);
  edit("an earlier exact duplicate", 5, j);
  j = good;
  j[1] = replaced(j[1], "\"status\":\"[a-z]+\"", "\"status\":\"banana\"");
  edit("status banana", 2, j);
  j = good;
  j[2] = replaced(j[2], "\"steps\":[0-9]+", "\"steps\":\"abc\"");
  edit("abc in a numeric column", 3, j);
  j = good;
  j[3] = replaced(j[3], "\"summary\":\\{.*\\},\"error\"", "\"summary\":null,\"error\"");
  edit("a null summary", 4, j);
  j = good;
  j[1] = reseal(good[1], [](rt::TaskRecord& r) {
    r.status = "error";
    r.summary_json.clear();
    r.error = "x";
    r.values = {"0.5"};
  });
  edit("an error status with other values, checksum recomputed", 2, j);
  j = good;
  j[4] = reseal(good[4], [](rt::TaskRecord& r) { r.status = "banana"; });
  edit("status banana, checksum recomputed", 5, j);
  j = good;
  j[2] = reseal(good[2], [](rt::TaskRecord& r) { r.summary_json.clear(); });
  edit("a null summary, checksum recomputed", 3, j);
  j = good;
  j.insert(j.begin() + 1, reseal(good[3], [](rt::TaskRecord& r) { r.rank = 1; }));
  edit("an earlier duplicate, checksum recomputed", 5, j);
  j = good;
  j[0] = replaced(j[0], "\"format\":2", "\"format\":1");
  edit("a journal of format 1", 1, j);

  for (const Edit& e : edits) {
    WriteLines(journal, e.lines);
    const CliResult r = RunCli("batch " + study.string() + " --quiet --resume --out " + out);
    EXPECT_EQ(r.status, 2) << e.what << ": " << r.output;
    EXPECT_NE(r.output.find("journal.jsonl:" + std::to_string(e.line) + ": "), std::string::npos)
        << e.what << ": " << r.output;
    const CliResult c = RunCli("check " + out);
    EXPECT_NE(c.status, 0) << e.what << ": " << c.output;
    EXPECT_NE(c.output.find("journal.jsonl"), std::string::npos) << e.what << ": " << c.output;
  }
  WriteLines(journal, good);
  EXPECT_EQ(RunCli("batch " + study.string() + " --quiet --resume --out " + out).status, 0);
  EXPECT_EQ(RunCli("check " + out).status, 0);
}

// The fingerprint covers the bytes of every file the scenes read: a mesh edited between two
// sessions of a study is refused by --resume, naming it
TEST_F(BatchReliabilityTest, AnEditedMeshIsRefusedOnResumeNamingIt) {
  const fs::path scenes = fs::path(REGIONTRACK_SOURCE_DIR) / "scenes";
  fs::create_directories(dir_ / "meshes");
  fs::copy_file(scenes / "gate3d.yaml", dir_ / "gate3d.yaml");
  fs::copy_file(scenes / "meshes" / "rock.obj", dir_ / "meshes" / "rock.obj");
  const fs::path study = Write("s.yaml",
                               "base: gate3d.yaml\nruns: 1\ncontrollers: [proposed]\n"
                               "set:\n  duration: 0.02\n");
  const std::string out = Out("o").string();
  ASSERT_EQ(RunCli("batch " + study.string() + " --quiet --out " + out).status, 0);
  EXPECT_NE(ReadFile(Out("o") / "journal.jsonl").find("rock.obj"), std::string::npos);

  // the same rock, its first vertex moved by 1 mm
  std::vector<std::string> obj = Lines(dir_ / "meshes" / "rock.obj");
  for (std::string& line : obj)
    if (line.rfind("v ", 0) == 0) {
      std::istringstream in(line.substr(2));
      double x = 0, y = 0, z = 0;
      in >> x >> y >> z;
      line = "v " + std::to_string(x + 1e-3) + " " + std::to_string(y) + " " + std::to_string(z);
      break;
    }
  WriteLines(dir_ / "meshes" / "rock.obj", obj);
  const CliResult r = RunCli("batch " + study.string() + " --quiet --resume --runs 2 --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("meshes/rock.obj had other contents"), std::string::npos) << r.output;
  EXPECT_EQ(Lines(Out("o") / "journal.jsonl").size(), 2u) << "a run was added";
}

// A dry run plans 100,000 cells without compiling each: each swept value once, at most
// 1000 scenes, saying what it checked and what not; a bad swept value is still refused
TEST_F(BatchReliabilityTest, ADryRunOfAHundredThousandCellsCompilesABoundedPlan) {
  auto study = [](const std::string& bad) {
    std::string durations, forces;
    for (int k = 0; k < 400; ++k) {
      durations += k ? ", " : "";
      durations += k == 300 ? bad : std::to_string(0.1 + 0.001 * k);
    }
    for (int k = 1; k <= 250; ++k) {
      forces += k > 1 ? ", " : "";
      forces += std::to_string(k);
    }
    return "base: " + Smoke() + "\nruns: 1\nsweep:\n  duration: [" + durations +
           "]\n  robots.max_force: [" + forces + "]\n";
  };
  const fs::path good = Write("s.yaml", study("0.5"));
  CliResult r = RunCli("batch " + good.string() + " --dry-run --out " + Out("o").string(),
                       "timeout -s KILL 300");
  ASSERT_EQ(r.status, 0) << r.output.substr(0, 2000);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      r.output, m,
      std::regex("checked: ([0-9]+) of the 650 swept values, in ([0-9]+) of the 100000 cells "
                 "with every controller \\(([0-9]+) scene\\(s\\) compiled, at most 1000\\)")))
      << r.output.substr(r.output.size() - 2000);
  EXPECT_EQ(std::stoi(m[3]), 2 * std::stoi(m[2]));
  EXPECT_LE(std::stoi(m[3]), 1000);
  EXPECT_NE(r.output.find("not checked: the other " + std::to_string(100000 - std::stoi(m[2])) +
                          " cells"),
            std::string::npos);
  EXPECT_NE(r.output.find("100000 cell(s) x 1 run(s) x 2 controller(s) = 200000 simulations"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(Out("o")));

  const fs::path bad = Write("bad.yaml", study("-1.0"));
  r = RunCli("batch " + bad.string() + " --dry-run --out " + Out("o").string(),
             "timeout -s KILL 300");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(
      std::regex_search(r.output, std::regex("bad\\.yaml:4:[0-9]+: sweep\\.duration\\.300: ")))
      << r.output;
  EXPECT_FALSE(fs::exists(Out("o")));
}

}  // namespace
