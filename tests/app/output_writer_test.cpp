// The one output writer (app/common/output_writer.h): atomic and unique temporaries, checked
// writes naming the file, the directory lock, the manifest and the run-directory check.
#include "app/common/output_writer.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/cli_util.h"

namespace {

namespace fs = std::filesystem;
using rt::test::ReadFile;

class OutputWriterTest : public rt::test::TempDirTest {
 protected:
  OutputWriterTest() : TempDirTest("regiontrack_writer_") {}
  int CountTemporaries() const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_))
      n += e.path().filename().string().find(".tmp") != std::string::npos;
    return n;
  }
};

TEST_F(OutputWriterTest, WritesAtomicallyWithTheSizeAndSha256) {
  const rt::FileDigest d = rt::WriteFileAtomically(dir_ / "a.txt", "abc");
  EXPECT_EQ(ReadFile(dir_ / "a.txt"), "abc");
  EXPECT_EQ(d.name, "a.txt");
  EXPECT_EQ(d.size, 3u);
  // FIPS 180-2 test vector
  EXPECT_EQ(d.sha256, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(rt::DigestFile(dir_ / "a.txt").sha256, d.sha256);
  EXPECT_EQ(CountTemporaries(), 0);
}

TEST_F(OutputWriterTest, LargeWritesAreBufferedAndHashedWhole) {
  const std::string big(3 << 20, 'x');
  rt::AtomicFile f(dir_ / "big");
  f.Write("head");
  f.Write(big);
  f.Write("tail");
  EXPECT_FALSE(fs::exists(dir_ / "big")) << "nothing under the final name before Commit";
  const rt::FileDigest d = f.Commit();
  EXPECT_EQ(d.size, big.size() + 8);
  EXPECT_EQ(ReadFile(dir_ / "big"), "head" + big + "tail");
  EXPECT_EQ(rt::DigestFile(dir_ / "big").sha256, d.sha256);
}

TEST_F(OutputWriterTest, TemporariesAreUniquePerCallAndRemovedWhenNotCommitted) {
  {
    rt::AtomicFile a(dir_ / "same.csv"), b(dir_ / "same.csv");
    EXPECT_NE(a.temp_path(), b.temp_path());
    EXPECT_NE(a.temp_path().filename().string().find(std::to_string(::getpid())),
              std::string::npos);
    a.Write("from a\n");
    b.Write("from b\n");
    a.Commit();
    EXPECT_EQ(ReadFile(dir_ / "same.csv"), "from a\n");
    b.Commit();
    EXPECT_EQ(ReadFile(dir_ / "same.csv"), "from b\n");  // whole files, never interleaved
    rt::AtomicFile c(dir_ / "never.csv");
    c.Write("lost");
    c.Sync();
  }  // c destroyed uncommitted
  EXPECT_FALSE(fs::exists(dir_ / "never.csv"));
  EXPECT_EQ(CountTemporaries(), 0);
}

// AtomicPath: a file another program (ffmpeg) writes by its path, committed like AtomicFile
TEST_F(OutputWriterTest, AtomicPathsAreUniqueKeepTheExtensionAndAreRemovedWhenNotCommitted) {
  std::ofstream(dir_ / "v.mp4") << "previous";
  {
    rt::AtomicPath a(dir_ / "v.mp4"), b(dir_ / "v.mp4");
    EXPECT_NE(a.temp_path(), b.temp_path());
    EXPECT_EQ(a.temp_path().parent_path(), dir_);
    EXPECT_EQ(
        a.temp_path().filename().string().rfind(".v.mp4.tmp-" + std::to_string(::getpid()), 0), 0u)
        << a.temp_path();
    EXPECT_EQ(a.temp_path().extension(), ".mp4");
    EXPECT_TRUE(fs::exists(a.temp_path())) << "reserved (O_EXCL) at construction";
    std::ofstream(a.temp_path()) << "new video";  // the other program writes it
    EXPECT_EQ(ReadFile(dir_ / "v.mp4"), "previous") << "nothing under the final name yet";
    a.Commit();
    EXPECT_EQ(ReadFile(dir_ / "v.mp4"), "new video");
    EXPECT_FALSE(fs::exists(a.temp_path()));
    std::ofstream(b.temp_path()) << "half a video";
  }  // b destroyed uncommitted
  EXPECT_EQ(ReadFile(dir_ / "v.mp4"), "new video");
  EXPECT_EQ(CountTemporaries(), 0);
  try {
    rt::AtomicPath missing(dir_ / "missing_dir" / "x.mp4");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.mp4"), std::string::npos) << e.what();
  }
}

TEST_F(OutputWriterTest, ErrorsNameTheFile) {
  try {
    rt::WriteFileAtomically(dir_ / "missing_dir" / "x.csv", "x");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.csv"), std::string::npos) << e.what();
  }
}

TEST_F(OutputWriterTest, ASecondLockOnADirectoryIsRefusedNamingTheHolder) {
  {
    rt::DirectoryLock first(dir_ / "run");
    // flock locks belong to the open file description: a second open in this process
    // conflicts as a second process would
    try {
      rt::DirectoryLock second(dir_ / "run");
      FAIL() << "the second lock must be refused";
    } catch (const rt::OutputLockedError& e) {
      EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(::getpid())), std::string::npos)
          << e.what();
    }
  }
  rt::DirectoryLock again(dir_ / "run");  // released with the first
}

TEST_F(OutputWriterTest, ManifestCheckSaysOkPartialOrMixed) {
  const fs::path run = dir_ / "run";
  fs::create_directories(run);
  EXPECT_EQ(rt::CheckRunDirectory(run).state, rt::RunDirectoryState::kPartial)  // no manifest
      << "a directory without a manifest never finished writing";
  const std::string id = rt::NewRunId();
  EXPECT_EQ(id.size(), 32u);
  EXPECT_NE(id, rt::NewRunId());
  std::vector<rt::FileDigest> files;
  files.push_back(rt::WriteFileAtomically(run / "timeseries.csv", "1,2\n"));
  files.push_back(rt::WriteFileAtomically(run / "scene.resolved.yaml", "name: x\n"));
  files.push_back(rt::WriteFileAtomically(run / "summary.json", "{\"run_id\": \"" + id + "\"}\n"));
  rt::WriteManifest(run, id, files);
  rt::RunDirectoryCheck c = rt::CheckRunDirectory(run);
  EXPECT_EQ(c.state, rt::RunDirectoryState::kOk);
  EXPECT_EQ(c.run_id, id);

  std::ofstream(run / "timeseries.csv") << "1,3\n";  // same size, another run's content
  c = rt::CheckRunDirectory(run);
  EXPECT_EQ(c.state, rt::RunDirectoryState::kMixed);
  ASSERT_FALSE(c.problems.empty());
  EXPECT_NE(c.problems.front().find("timeseries.csv"), std::string::npos) << c.problems.front();

  fs::remove(run / "timeseries.csv");
  EXPECT_EQ(rt::CheckRunDirectory(run).state, rt::RunDirectoryState::kPartial);

  rt::WriteFileAtomically(run / "timeseries.csv", "1,2\n");
  std::ofstream(run / "robots.csv") << "left by an earlier run\n";
  EXPECT_EQ(rt::CheckRunDirectory(run).state, rt::RunDirectoryState::kMixed);
}

TEST_F(OutputWriterTest, TemporaryNamesCarryTheWritersPid) {
  EXPECT_EQ(rt::TemporaryOwner(".robots.csv.tmp-123-4"), 123);
  EXPECT_EQ(rt::TemporaryOwner(".v.mp4.tmp-99-0.mp4"), 99);
  for (const char* not_one : {"robots.csv", ".robots.csv", ".x.tmp-", ".x.tmp-12", ".x.tmp-12-",
                              ".x.tmp-a-1", "x.tmp-1-2", ".x.tmp-1-2z", ".lock"})
    EXPECT_FALSE(rt::TemporaryOwner(not_one)) << not_one;
  rt::AtomicFile file(dir_ / "a.txt");
  EXPECT_EQ(rt::TemporaryOwner(file.temp_path().filename().string()), ::getpid());
  rt::AtomicPath video(dir_ / "v.mp4");
  EXPECT_EQ(rt::TemporaryOwner(video.temp_path().filename().string()), ::getpid());
}

TEST_F(OutputWriterTest, StaleTemporariesOfDeadProcessesAreRemovedOthersKept) {
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const std::string gone = ".a.csv.tmp-" + std::to_string(dead) + "-0";
  const std::string mine = ".a.csv.tmp-" + std::to_string(::getpid()) + "-0";
  const std::string parent = ".b.csv.tmp-" + std::to_string(::getppid()) + "-1";
  const std::string linked = ".c.csv.tmp-" + std::to_string(dead) + "-2";
  for (const std::string& name : {gone, mine, parent, std::string("plain.csv")})
    std::ofstream(dir_ / name) << "x";
  fs::create_symlink(dir_ / "plain.csv", dir_ / linked);
  EXPECT_EQ(rt::RemoveStaleTemporaries(dir_, ".b."), std::vector<std::string>{});
  EXPECT_EQ(rt::RemoveStaleTemporaries(dir_), std::vector<std::string>{gone});
  for (const std::string& name : {mine, parent, std::string("plain.csv"), linked})
    EXPECT_TRUE(fs::exists(fs::symlink_status(dir_ / name))) << name;
  // a directory lock sweeps its directory
  std::ofstream(dir_ / gone) << "x";
  { const rt::DirectoryLock lock(dir_); }
  EXPECT_FALSE(fs::exists(dir_ / gone));
}

TEST_F(OutputWriterTest, ALockThatIsALinkADirectoryOrAFifoIsRefusedNeverFollowed) {
  std::ofstream(dir_ / "target") << "keep";
  fs::create_directories(dir_ / "link");
  fs::create_symlink(dir_ / "target", dir_ / "link" / ".lock");
  EXPECT_THROW(rt::DirectoryLock lock(dir_ / "link"), rt::OutputLockedError);
  EXPECT_EQ(ReadFile(dir_ / "target"), "keep");
  fs::create_symlink(dir_ / "absent", dir_ / "dangling");
  fs::create_directories(dir_ / "d2");
  fs::create_symlink(dir_ / "absent", dir_ / "d2" / ".lock");
  EXPECT_THROW(rt::DirectoryLock lock(dir_ / "d2"), rt::OutputLockedError);
  EXPECT_FALSE(fs::exists(dir_ / "absent")) << "a dangling link's target was created";
  fs::create_directories(dir_ / "dir" / ".lock");
  EXPECT_THROW(rt::DirectoryLock lock(dir_ / "dir"), rt::OutputLockedError);
  fs::create_directories(dir_ / "fifo");
  ASSERT_EQ(::mkfifo((dir_ / "fifo" / ".lock").c_str(), 0644), 0);
  EXPECT_THROW(rt::DirectoryLock lock(dir_ / "fifo"), rt::OutputLockedError);
}

TEST_F(OutputWriterTest, AStudyDirectoryIsRecognisedAndItsJournalCheckedThroughTheHook) {
  const fs::path study = dir_ / "study";
  fs::create_directories(study);
  EXPECT_NO_THROW(rt::RefuseStudyDirectory(study, "--out"));
  std::vector<rt::FileDigest> files;
  for (const char* name : {"runs.csv", "summary.json", "timing.csv", "journal.jsonl"})
    files.push_back(rt::WriteFileAtomically(study / name, "{}\n"));
  rt::WriteManifest(study, rt::NewRunId(), files);
  EXPECT_THROW(rt::RefuseStudyDirectory(study, "--out"), rt::OutputDirectoryError);
  EXPECT_EQ(rt::CheckRunDirectory(study).state, rt::RunDirectoryState::kOk);
  fs::path seen;
  const rt::RunDirectoryCheck c = rt::CheckRunDirectory(study, [&](const fs::path& journal) {
    seen = journal;
    return std::vector<std::string>{"record 3 is bad"};
  });
  EXPECT_EQ(seen, study / "journal.jsonl");
  EXPECT_EQ(c.state, rt::RunDirectoryState::kMixed);
  EXPECT_NO_THROW(rt::RefuseRunDirectory(study, "--out"));
  fs::remove(study / "journal.jsonl");  // the manifest still names it
  EXPECT_THROW(rt::RefuseStudyDirectory(study, "--out"), rt::OutputDirectoryError);
  EXPECT_NO_THROW(rt::RefuseRunDirectory(study, "--out"));
}

TEST_F(OutputWriterTest, ARunDirectoryIsRecognised) {
  const fs::path run = dir_ / "run";
  EXPECT_NO_THROW(rt::RefuseRunDirectory(run, "--out"));  // not there yet
  fs::create_directories(run);
  EXPECT_NO_THROW(rt::RefuseRunDirectory(run, "--out"));
  const rt::FileDigest d = rt::WriteFileAtomically(run / "timeseries.csv", "t\n");
  EXPECT_THROW(rt::RefuseRunDirectory(run, "--out"), rt::OutputDirectoryError);
  rt::WriteManifest(run, rt::NewRunId(), {d});
  fs::remove(run / "timeseries.csv");  // the manifest still names it
  EXPECT_THROW(rt::RefuseRunDirectory(run, "--out"), rt::OutputDirectoryError);
  EXPECT_NO_THROW(rt::RefuseStudyDirectory(run, "--out"));
}

}  // namespace
