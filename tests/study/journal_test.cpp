// Tests for app/study/journal: records round-trip exactly, and a journal cut anywhere (a
// SIGKILL in the middle of a write) reads back as its complete lines and is cut there on resume.
#include "app/study/journal.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "app/output/run_outputs.h"
#include "app/sim/simulation.h"

namespace rt {
namespace {

namespace fs = std::filesystem;

TaskRecord Sample(int64_t run) {
  TaskRecord r;
  r.run = run;
  r.controller = "proposed";
  r.seed = 18446744073709551557ULL;
  r.status = "success";
  r.values = {"0.1", "[1, 0]", "0.30000000000000004"};
  r.per_robot = {{1.0 / 3.0, 2.5e-300, 1e300}};
  RunSummary s;
  s.scene = "s";
  s.seed = r.seed;
  s.peak_tau_norm = 0.1234567890123456789;
  s.completed = s.success = true;
  r.summary_json = SummaryJson(s);
  r.error = "";
  r.rank = 3;
  return r;
}

JournalHeader Header(const std::string& fingerprint) {
  JournalHeader h;
  h.fingerprint = fingerprint;
  h.study = "study.yaml";
  h.version = "0.1.0";
  h.inputs = {{"base.yaml", "0123456789abcdef"}};
  return h;
}

/// The record's line with one field of its JSON replaced and sealed again: what a careful hand
/// edit (one that also recomputes the checksum) gives.
std::string Resealed(const TaskRecord& r, const std::string& key, const nlohmann::json& value) {
  const std::string line = RecordLine(r);
  nlohmann::ordered_json j =
      nlohmann::ordered_json::parse(line.substr(0, line.rfind(",\"sha256\"")) + "}");
  j[key] = value;
  return SealLine(j.dump());
}

class JournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("batch_journal_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(JournalTest, RecordsRoundTripExactly) {
  const TaskRecord r = Sample(7);
  const std::string line = RecordLine(r);
  ASSERT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\n'), line.size() - 1);  // one line
  const std::optional<TaskRecord> back = ParseRecordLine(line);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->run, 7);
  EXPECT_EQ(back->seed, r.seed);
  EXPECT_EQ(back->values, r.values);
  EXPECT_EQ(back->per_robot, r.per_robot);  // bit for bit
  EXPECT_EQ(back->rank, 3);
  EXPECT_EQ(RecordLine(*back), line);
  EXPECT_FALSE(ParseRecordLine("{\"run\": 1"));
  EXPECT_FALSE(ParseRecordLine("not json"));
}

TEST_F(JournalTest, ATruncatedLastLineIsDroppedAndCutOnResume) {
  const fs::path path = dir_ / "journal.jsonl";
  {
    Journal j = Journal::Create(path, Header("abc"));
    for (int k = 0; k < 3; ++k) j.Append(RecordLine(Sample(k)));
  }
  const std::string full = [&] {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }();
  const JournalContents complete = ReadJournal(path);
  ASSERT_TRUE(complete.header);
  EXPECT_EQ(complete.header->fingerprint, "abc");
  EXPECT_EQ(complete.records.size(), 3u);
  EXPECT_EQ(complete.valid_bytes, full.size());
  EXPECT_FALSE(complete.truncated_tail);

  // every cut inside the last record loses that record only
  const size_t last_start = full.rfind('\n', full.size() - 2) + 1;
  for (size_t cut = last_start + 1; cut < full.size(); cut += 37) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << full.substr(0, cut);
    const JournalContents c = ReadJournal(path);
    EXPECT_EQ(c.records.size(), 2u) << cut;
    EXPECT_TRUE(c.truncated_tail);
    EXPECT_EQ(c.valid_bytes, last_start);
  }
  // resuming cuts the partial line off before appending
  {
    Journal j = Journal::Continue(path, ReadJournal(path).valid_bytes);
    j.Append(RecordLine(Sample(9)));
  }
  const JournalContents resumed = ReadJournal(path);
  EXPECT_EQ(resumed.records.size(), 3u);
  EXPECT_EQ(resumed.records.back().run, 9);
  EXPECT_TRUE(resumed.problem.empty()) << resumed.problem;
  EXPECT_FALSE(resumed.truncated_tail);
}

TEST_F(JournalTest, AFileThatIsNotAJournalHasNoHeader) {
  std::ofstream(dir_ / "other.jsonl") << "hello\n";
  EXPECT_FALSE(ReadJournal(dir_ / "other.jsonl").header);
  EXPECT_FALSE(ReadJournal(dir_ / "missing.jsonl").header);
}

TEST_F(JournalTest, TheSweepCellRoundTrips) {
  TaskRecord r = Sample(4);
  r.cell = 12;
  const std::optional<TaskRecord> back = ParseRecordLine(RecordLine(r));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->cell, 12);
  EXPECT_EQ(back->run, 4);
}

// Every line is sealed: the SHA-256 of its JSON. A record written without one (format 1), or
// with any byte changed, is not a record.
TEST_F(JournalTest, ARecordWithoutItsChecksumOrWithAnyByteChangedIsRefused) {
  const std::string line = RecordLine(Sample(2));
  ASSERT_NE(line.find(",\"sha256\":\""), std::string::npos) << line;
  std::string problem;
  EXPECT_TRUE(ParseRecordLine(line, &problem)) << problem;
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"\"run\":2", "\"run\":3"},
           {"\"cell\":0", "\"cell\":1"},
           {"\"peak_tau_norm\":0.12345678901234568", "\"peak_tau_norm\":0.2"},
           {"\"status\":\"success\"", "\"status\":\"failure\""}}) {
    std::string edited = line;
    const size_t at = edited.find(from);
    ASSERT_NE(at, std::string::npos) << from << " in " << line;
    edited.replace(at, from.size(), to);
    problem.clear();
    EXPECT_FALSE(ParseRecordLine(edited, &problem)) << to;
    EXPECT_NE(problem.find("the checksum does not match"), std::string::npos) << problem;
  }
  // a record of format 1: no checksum
  problem.clear();
  EXPECT_FALSE(ParseRecordLine(
      R"({"cell":0,"run":2,"controller":"proposed","seed":5,"status":"invalid","values":[],)"
      R"("per_robot":[],"summary":null,"error":"x","rank":0})",
      &problem));
  EXPECT_NE(problem.find("no checksum"), std::string::npos) << problem;
  EXPECT_FALSE(ParseRecordLine("{\"run\": 1"));
  EXPECT_FALSE(ParseRecordLine("not json"));
}

// A record sealed again after an edit still has every field typed and checked, each against
// the others.
TEST_F(JournalTest, EveryFieldOfARecordIsTypedAndChecked) {
  const TaskRecord good = Sample(1);
  nlohmann::json summary = nlohmann::json::parse(good.summary_json);
  auto with = [&](const char* key, const nlohmann::json& value) {
    nlohmann::json s = summary;
    s[key] = value;
    return s;
  };
  TaskRecord invalid = good;
  invalid.status = "invalid";
  invalid.summary_json.clear();
  invalid.error = "invalid sampled scene: x";
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {Resealed(good, "status", "banana"), "status: expected success, failure", "banana"},
      {Resealed(good, "run", "abc"), "run: expected a count", "run abc"},
      {Resealed(good, "cell", -1), "cell: expected a count", "cell -1"},
      {Resealed(good, "seed", -5), "seed: expected an unsigned", "seed -5"},
      {Resealed(good, "rank", 1.5), "rank: expected a count", "rank 1.5"},
      {Resealed(good, "controller", 3), "controller: expected", "controller 3"},
      {Resealed(good, "values", {1, 2}), "values: expected a list of strings", "values"},
      {Resealed(good, "per_robot", {{"x"}}), "per_robot: expected lists of numbers", "per_robot"},
      {Resealed(good, "summary", nullptr), "a success run has its summary", "null summary"},
      {Resealed(good, "summary", with("peak_tau_norm", "abc")),
       "summary.peak_tau_norm: expected number", "abc in a number"},
      {Resealed(good, "summary", with("success", false)), "contradicts its summary", "success"},
      {Resealed(good, "summary", with("seed", 7)), "is not the record's seed", "summary seed"},
      {Resealed(good, "summary", with("extra", 1)), "summary: unknown key extra", "extra key"},
      {Resealed(good, "error", "boom"), "a success run has no error message", "error text"},
      {Resealed(good, "extra", 1), "unknown key extra", "extra field"},
      {Resealed(invalid, "summary", summary), "an invalid run has none", "invalid + summary"},
      {Resealed(invalid, "error", ""), "an invalid run says what went wrong", "no error"},
  };
  for (const auto& [line, expected, what] : cases) {
    std::string problem;
    EXPECT_FALSE(ParseRecordLine(line, &problem)) << what;
    EXPECT_NE(problem.find(expected), std::string::npos) << what << ": " << problem;
  }
  std::string problem;
  EXPECT_TRUE(ParseRecordLine(RecordLine(invalid), &problem)) << problem;
}

// Records read back carry their journal line (1-based, the header is line 1); the first line
// that is not a record is the journal's problem, and reading stops there.
TEST_F(JournalTest, RecordsReadBackKnowTheirLineAndTheFirstBadLineIsTheProblem) {
  const fs::path path = dir_ / "journal.jsonl";
  {
    Journal j = Journal::Create(path, Header("fp"));
    j.Append(RecordLine(Sample(0)) + RecordLine(Sample(1)) + "not a record\n" +
             RecordLine(Sample(2)));
  }
  const JournalContents c = ReadJournal(path);
  ASSERT_TRUE(c.header);
  EXPECT_EQ(c.header->inputs.size(), 1u);
  ASSERT_EQ(c.records.size(), 2u);
  EXPECT_EQ(c.records[0].line, 2);
  EXPECT_EQ(c.records[1].line, 3);
  EXPECT_EQ(c.problem_line, 4);
  EXPECT_NE(c.problem.find("no checksum"), std::string::npos) << c.problem;
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// A journal of format 1 (no checksums) is recognised as a journal and refused as such; a
// header whose checksum does not match is refused too.
TEST_F(JournalTest, AnOlderFormatOrAnEditedHeaderIsAProblem) {
  const fs::path path = dir_ / "journal.jsonl";
  std::ofstream(path) << R"({"journal":"regiontrack-study-journal","format":1,"fingerprint":"ab",)"
                         R"("study":"s.yaml","regiontrack":"0.0.9"})"
                      << "\n";
  JournalContents c = ReadJournal(path);
  ASSERT_TRUE(c.header);
  EXPECT_EQ(c.header->format, 1);
  EXPECT_EQ(c.problem_line, 1);
  EXPECT_NE(c.problem.find("format 1 (regiontrack 0.0.9)"), std::string::npos) << c.problem;

  { (void)Journal::Create(path, Header("fp")); }
  std::string text;
  {
    std::ifstream in(path);
    std::getline(in, text);
  }
  text.replace(text.find("\"fp\""), 4, "\"fq\"");
  std::ofstream(path, std::ios::trunc) << text << "\n";
  c = ReadJournal(path);
  ASSERT_TRUE(c.header);
  EXPECT_NE(c.problem.find("header: the checksum does not match"), std::string::npos) << c.problem;
}

}  // namespace
}  // namespace rt
