// Tests for app/study/journal: records round-trip exactly, and a journal cut anywhere (a
// SIGKILL in the middle of a write) reads back as its complete lines and is cut there on resume.
#include "app/study/journal.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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
  r.summary_json = R"({"scene":"s","peak_tau_norm":0.1234567890123456789,"time_all_inside":null})";
  r.error = "";
  r.rank = 3;
  return r;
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
    Journal j = Journal::Create(path, JournalHeader{"abc", "study.yaml", "0.1.0"});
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
  EXPECT_EQ(resumed.bad_lines, 0);
  EXPECT_FALSE(resumed.truncated_tail);
}

TEST_F(JournalTest, AFileThatIsNotAJournalHasNoHeader) {
  std::ofstream(dir_ / "other.jsonl") << "hello\n";
  EXPECT_FALSE(ReadJournal(dir_ / "other.jsonl").header);
  EXPECT_FALSE(ReadJournal(dir_ / "missing.jsonl").header);
}

TEST_F(JournalTest, TheSweepCellRoundTripsAndOlderRecordsAreCellZero) {
  TaskRecord r = Sample(4);
  r.cell = 12;
  const std::optional<TaskRecord> back = ParseRecordLine(RecordLine(r));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->cell, 12);
  EXPECT_EQ(back->run, 4);
  // a record written before sweeps existed has no "cell"
  const std::optional<TaskRecord> old =
      ParseRecordLine(R"({"run":2,"controller":"proposed","seed":5,"status":"success","values":[],)"
                      R"("per_robot":[],"summary":null,"error":"","rank":0})");
  ASSERT_TRUE(old);
  EXPECT_EQ(old->cell, 0);
  EXPECT_EQ(old->run, 2);
}

}  // namespace
}  // namespace rt
