// The reliability of `regiontrack run` and `check` end to end: concurrent runs, mixed and
// partial directories, non-finite values, command-line values, a full disk, collision steps
// with monitor.check_every, signals and temporaries, and the frames and video outputs through
// the same writer and lock.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "app/common/output_writer.h"
#include "tests/cli_util.h"

namespace {

namespace fs = std::filesystem;
using rt::test::CliResult;
using rt::test::ReadFile;

CliResult RunCli(const std::string& args) { return rt::test::RunBinary(REGIONTRACK_BINARY, args); }

/// The real ffmpeg on PATH, or "".
std::string FindFfmpeg() {
  const CliResult r = rt::test::RunBinary("command", "-v ffmpeg");
  std::string path = r.output;
  while (!path.empty() && (path.back() == '\n' || path.back() == ' ')) path.pop_back();
  return r.status == 0 ? path : "";
}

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
  /// Starts `regiontrack ARGS...` in the background, its output to dir_/spawned.log.
  pid_t Spawn(const std::vector<std::string>& args) {
    std::vector<std::string> argv_text = {REGIONTRACK_BINARY};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string log = (dir_ / "spawned.log").string();
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    pid_t pid = -1;
    if (posix_spawn(&pid, REGIONTRACK_BINARY, &actions, nullptr, argv.data(), environ) != 0)
      pid = -1;
    posix_spawn_file_actions_destroy(&actions);
    return pid;
  }
  /// Waits (at most 60 s) until `ready()` or the process ends; true when ready and running.
  static bool WaitUntil(pid_t pid, const std::function<bool()>& ready, int& status) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      if (ready()) return true;
      if (::waitpid(pid, &status, WNOHANG) == pid) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }
  /// A process id that no process has (a child that has exited and been reaped).
  static pid_t DeadPid() {
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    ::waitpid(pid, nullptr, 0);
    return pid;
  }
  /// An executable `ffmpeg` in dir_/fake_bin running `script` (sh), for PATH=dir_/fake_bin.
  std::string FakeFfmpeg(const std::string& script) {
    const fs::path bin = dir_ / "fake_bin";
    fs::create_directories(bin);
    std::ofstream(bin / "ffmpeg") << "#!/bin/sh\n" << script << "\n";
    fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
    return "PATH=" + bin.string() + ":$PATH";
  }
};

// a second run into a directory being written is refused, naming the holder's pid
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

#ifdef REGIONTRACK_HAVE_RENDER
// a frames directory being written is locked like a run directory; the
// refused run writes nothing (no frame, no video, no temporary)
TEST_F(ReliabilityTest, ASecondRunIntoALockedFramesDirectoryIsRefusedNamingTheHolder) {
  const fs::path frames = dir_ / "frames", out = dir_ / "run", video = dir_ / "v.mp4";
  const std::string args = "run " + Scene("smoke.yaml") + " --quiet --fps 10 --size 64x64";
  {
    const rt::DirectoryLock held(frames);  // this test process is "the first run"
    const CliResult r = RunCli(args + " --frames " + frames.string() + " --video " +
                               video.string() + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("pid " + std::to_string(::getpid())), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(frames.string()), std::string::npos) << r.output;
    EXPECT_TRUE(Visible(frames).empty()) << "the refused run must write no frame";
    if (fs::exists(out)) {
      EXPECT_TRUE(Visible(out).empty()) << "nor a run output";
    }
    EXPECT_FALSE(fs::exists(video)) << "nor the video";
    EXPECT_FALSE(AnyTemporary(dir_)) << "nor leave a temporary";
  }
  // the lock went with its holder
  CliResult r = RunCli(args + " --frames " + frames.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(frames / "frame_000019.png"));
  // frames into the run directory itself: the run's own lock covers them
  r = RunCli(args + " --frames " + out.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "frame_000019.png"));
}

// --video is atomic: ffmpeg encodes to a unique temporary next to the target, renamed into
// place when the video is complete. Killed mid-run, the previous file keeps its name and
// content; a finished run replaces it whole and leaves no temporary.
TEST_F(ReliabilityTest, AVideoIsEncodedToATemporaryAndRenamedIntoPlace) {
  const fs::path video = dir_ / "v.mp4", out = dir_ / "run";
  std::ofstream(video) << "previous";
  auto temporaries = [&] {
    std::vector<fs::path> found;
    for (const auto& e : fs::directory_iterator(dir_))
      if (e.path().filename().string().rfind(".v.mp4.tmp-", 0) == 0) found.push_back(e.path());
    return found;
  };

  // a long run (30 s simulated, 150 frames), killed as soon as its temporary exists
  const std::vector<std::string> argv_text = {REGIONTRACK_BINARY,
                                              "run",
                                              Scene("smoke.yaml"),
                                              "--quiet",
                                              "--duration",
                                              "30",
                                              "--fps",
                                              "5",
                                              "--size",
                                              "64x64",
                                              "--video",
                                              video.string(),
                                              "--out",
                                              out.string()};
  std::vector<char*> argv;
  for (const std::string& a : argv_text) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, REGIONTRACK_BINARY, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  bool running = true;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  // until ffmpeg has opened and written its temporary (so that the orphaned ffmpeg cannot
  // create it again after the kill)
  auto written = [&] {
    const std::vector<fs::path> t = temporaries();
    std::error_code ec;
    return t.size() == 1 && fs::file_size(t[0], ec) > 0 && !ec;
  };
  while (!written() && std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      running = false;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::vector<fs::path> during = temporaries();
  const std::string during_content = ReadFile(video);
  if (running) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  ASSERT_TRUE(running) << "the run ended before the test saw its temporary";
  ASSERT_EQ(during.size(), 1u) << "ffmpeg must write a temporary next to the video";
  EXPECT_NE(during[0].filename().string().find(std::to_string(pid)), std::string::npos)
      << during[0] << " is not unique to the process " << pid;
  EXPECT_EQ(during[0].extension(), ".mp4") << "the temporary keeps the container's extension";
  EXPECT_EQ(during_content, "previous") << "the video's name was written while encoding";
  EXPECT_EQ(ReadFile(video), "previous") << "a killed run replaced the video";

  // a SIGKILL leaves its temporary (hidden, never under the final name); a finished run
  // replaces the video whole and leaves none of its own
  for (const fs::path& t : temporaries()) fs::remove(t);
  const CliResult r = RunCli("run " + Scene("smoke.yaml") + " --quiet --fps 10 --size 64x64" +
                             " --video " + video.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string mp4 = ReadFile(video);
  ASSERT_GT(mp4.size(), 1000u);
  EXPECT_EQ(mp4.substr(4, 4), "ftyp") << "an MP4 file";
  EXPECT_TRUE(temporaries().empty());
}
#endif

// a run directory says which files belong to one run; `check` tells ok / mixed / partial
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

// a state that diverges at run time stops the run (exit 3, the reason), no inf cell
// written. k_s dt / M = 10000 x 0.001 / 1.5 > 2 makes the sampled sliding-variable loop
// unstable (docs/controller.md): |s| grows by orders of magnitude per step until the input
// overflows. The loader cannot see this coming (every value at t = 0 is finite), and the
// monitor's bounds are pushed out of the way so that the non-finite stop, not the bounds
// stop, is the one that fires. (A huge region centre is refused at load: SceneHardening.)
TEST_F(ReliabilityTest, NonFiniteValuesStopTheRunWithExit3AndTheReason) {
  const fs::path out = dir_ / "inf";
  const CliResult r = RunCli("run " + Scene("smoke.yaml") +
                             " --quiet --set controller.k_s=10000 --set monitor.bounds=1e300"
                             " --out " +
                             out.string());
  ASSERT_NE(r.status, 2) << "the loader must accept this scene for the test to mean anything: "
                         << r.output;
  EXPECT_EQ(r.status, 3) << r.output;
  const std::string summary = ReadFile(out / "summary.json");
  EXPECT_NE(summary.find("\"failure_reason\": \"stopped: non-finite"), std::string::npos)
      << summary;
  EXPECT_NE(summary.find("at t = "), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"completed\": false"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"final_max_violation\": null"), std::string::npos) << summary;
  for (const char* name : {"timeseries.csv", "robots.csv"}) {
    const std::string csv = ReadFile(out / name);
    EXPECT_NE(csv.find('\n'), std::string::npos) << name << ": at least the header";
    EXPECT_EQ(csv.find("inf"), std::string::npos) << name << ": " << csv.substr(0, 400);
    EXPECT_EQ(csv.find("nan"), std::string::npos) << name << ": " << csv.substr(0, 400);
  }
  EXPECT_EQ(RunCli("check " + out.string()).status, 0) << "a stopped run is a complete set";
}

// every command-line value is validated: exit 2, the option and the rule named,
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

// a full disk at the end: exit 1, the file named, no temporary and no final file left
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

#ifdef REGIONTRACK_HAVE_RENDER
// The same with a video on another disk: ffmpeg's video is renamed into place only with the
// run's own files, once they are all on disk, so a run that fails to write leaves no video under
// its name either (nor its temporary).
TEST_F(ReliabilityTest, AFullDiskAtTheEndLeavesNoVideoEither) {
  const fs::path mnt = dir_ / "small";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=64k") != 0)
    GTEST_SKIP() << "cannot mount a 64 KiB tmpfs here (needs root): " << std::strerror(errno);
  const fs::path out = mnt / "run", video = dir_ / "run.mp4";
  const CliResult r = RunCli("run " + Scene("smoke.yaml") + " --quiet --fps 5 --size 64x48 " +
                             "--video " + video.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("No space left"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(video)) << "the video of a failed run was committed";
  EXPECT_FALSE(AnyTemporary(dir_)) << "the video's temporary was left behind";
  EXPECT_FALSE(AnyTemporary(out)) << "a temporary was left behind";
  EXPECT_TRUE(Visible(out).empty()) << "no file of a failed run under a final name";
  ::umount(mnt.c_str());
}
#endif

// with monitor.check_every = k a penetration counts once per checked step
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

#ifdef REGIONTRACK_HAVE_RENDER
// ffmpeg's exit status is not the video: one that exits 0 but writes nothing, one whose file is
// cut off (a full disk: "Error writing trailer", exit 0), one that encodes fewer frames than it
// was given, and one that fails. Each run exits 1 naming the video and the reason, the earlier
// video keeps its name and content, and no temporary is left.
TEST_F(ReliabilityTest, AVideoThatIsNotWholeFailsTheRunAndReplacesNothing) {
  const fs::path video = dir_ / "v.mp4", out = dir_ / "run";
  // the output is ffmpeg's last argument; its input is read to the end (no broken pipe)
  const std::string last = "for a in \"$@\"; do out=$a; done; ";
  const std::string ffmpeg = FindFfmpeg();
  ASSERT_FALSE(ffmpeg.empty()) << "the real ffmpeg is needed to make a cut-off file";
  struct Case {
    const char* name;
    std::string script;
    const char* reason;
  };
  const std::vector<Case> cases = {
      {"writes nothing", last + "cat > /dev/null; exit 0", "is empty"},
      {"cut off",
       last + "'" + ffmpeg +
           "' \"$@\" || exit 9; size=$(stat -c %s \"$out\"); truncate -s $((size / 2)) \"$out\"",
       "cut off"},
      {"no moov",
       last + "cat > /dev/null; printf '\\000\\000\\000\\020ftypisom\\000\\000\\002\\000'"
              " > \"$out\"",
       "no 'moov'"},
      // every frame read, only the first encoded (4096 bytes: one 32x32 RGBA frame)
      {"one frame",
       last + "head -c 4096 > \"$out.raw\"; cat > /dev/null; '" + ffmpeg +
           "' -hide_banner -loglevel error -y -f rawvideo -pix_fmt rgba -s 32x32 -i "
           "\"$out.raw\" -c:v libx264 -pix_fmt yuv420p -f mp4 \"$out\"; rm \"$out.raw\"",
       "holds 1 frames, 20 were written"},
      {"fails", last + "cat > /dev/null; exit 5", "exit status 5"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::ofstream(video) << "previous";
    const CliResult r = rt::test::RunBinary(REGIONTRACK_BINARY,
                                            "run " + Scene("smoke.yaml") +
                                                " --quiet --fps 10 --size 32x32 --video " +
                                                video.string() + " --out " + out.string(),
                                            FakeFfmpeg(c.script));
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find(video.string()), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.reason), std::string::npos) << r.output;
    EXPECT_EQ(ReadFile(video), "previous") << "a failed video replaced the earlier one";
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().find(".v.mp4.tmp"), std::string::npos) << e.path();
  }
}

// The video onto a full disk: ffmpeg prints "Error writing trailer" and exits 0, its file has
// no index. The run exits 1 saying so; the earlier video stays, no temporary is left.
TEST_F(ReliabilityTest, AVideoOntoAFullDiskFailsAndKeepsTheEarlierVideo) {
  const fs::path mnt = dir_ / "small";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=24k") != 0)
    GTEST_SKIP() << "cannot mount a 24 KiB tmpfs here (needs root): " << std::strerror(errno);
  const fs::path video = mnt / "v.mp4";
  std::ofstream(video) << "previous";
  const CliResult r = RunCli("run " + Scene("smoke.yaml") + " --quiet --fps 30 --size 256x256" +
                             " --video " + video.string() + " --out " + (dir_ / "run").string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("no 'moov'"), std::string::npos) << r.output;
  EXPECT_EQ(ReadFile(video), "previous") << "a cut-off video replaced the earlier one";
  EXPECT_FALSE(AnyTemporary(mnt));
  ::umount(mnt.c_str());
}

// A run that fails after writing frames into a separate frames directory (its summary cannot
// be renamed into place) removes them: no partial frames are left behind.
TEST_F(ReliabilityTest, AFailedRunRemovesTheFramesItWrote) {
  const fs::path out = dir_ / "run", frames = dir_ / "frames";
  fs::create_directories(out / "summary.json");  // a directory: the rename fails
  const CliResult r = RunCli("run " + Scene("smoke.yaml") + " --quiet --fps 10 --size 32x32" +
                             " --frames " + frames.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("summary.json"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::is_directory(frames));
  EXPECT_TRUE(Visible(frames).empty()) << Visible(frames).size() << " frames left";
  EXPECT_FALSE(AnyTemporary(dir_));
}
#endif

// `check` opens regular files inside the directory only and never blocks: a manifest that is a
// directory or a FIFO, listed names outside the directory (`../x`, an absolute path, a
// symbolic link), and a manifest that lists none of the run's files, are each "not ok" (exit 1),
// without a crash, a hang or a size of a file outside.
TEST_F(ReliabilityTest, CheckOpensOnlyRegularFilesInsideTheDirectory) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string()).status, 0);
  const std::string manifest = ReadFile(out / "manifest.json");
  auto check = [&] {
    return rt::test::RunBinary(REGIONTRACK_BINARY, "check " + out.string(), "timeout 20");
  };
  auto expect_not_ok = [&](const char* what, const char* text) {
    SCOPED_TRACE(what);
    const CliResult c = check();
    EXPECT_EQ(c.status, 1) << c.output;  // not 124 (a hang), not 134 (an abort)
    EXPECT_EQ(c.output.find(": ok"), std::string::npos) << c.output;
    EXPECT_NE(c.output.find(text), std::string::npos) << c.output;
  };
  fs::remove(out / "manifest.json");
  fs::create_directory(out / "manifest.json");
  expect_not_ok("a directory", "is a directory");
  fs::remove(out / "manifest.json");
  ASSERT_EQ(::mkfifo((out / "manifest.json").c_str(), 0644), 0);
  expect_not_ok("a FIFO", "is a FIFO");
  fs::remove(out / "manifest.json");
  fs::create_symlink(dir_ / "elsewhere.json", out / "manifest.json");
  std::ofstream(dir_ / "elsewhere.json") << manifest;
  expect_not_ok("a symbolic link", "symbolic link");
  fs::remove(out / "manifest.json");

  // names outside the directory: never opened, so their size is never printed
  std::ofstream(dir_ / "x") << "twelve bytes";
  for (const std::string& name : {std::string("../x"), (dir_ / "x").string(),
                                  std::string("/etc/passwd"), std::string("sub/../../x")}) {
    std::string edited = manifest;
    const size_t at = edited.find("\"timeseries.csv\"");
    ASSERT_NE(at, std::string::npos);
    edited.replace(at, 16, "\"" + name + "\"");
    std::ofstream(out / "manifest.json", std::ios::trunc) << edited;
    expect_not_ok(name.c_str(), "not a file name");
    EXPECT_EQ(check().output.find("size 12"), std::string::npos);
  }
  // a listed file that is a symbolic link to a file outside
  fs::rename(out / "timeseries.csv", dir_ / "timeseries.csv");
  fs::create_symlink(dir_ / "timeseries.csv", out / "timeseries.csv");
  std::ofstream(out / "manifest.json", std::ios::trunc) << manifest;
  expect_not_ok("a listed symbolic link", "symbolic link");
  fs::remove(out / "timeseries.csv");
  fs::rename(dir_ / "timeseries.csv", out / "timeseries.csv");
  EXPECT_EQ(check().status, 0) << check().output;

  // no files listed, or one the run always writes left out
  std::string empty = manifest;
  empty.replace(empty.find("\"files\""), std::string::npos, "\"files\": []\n}\n");
  std::ofstream(out / "manifest.json", std::ios::trunc) << empty;
  expect_not_ok("files: []", "does not list summary.json");
}

// DIR/.lock a symbolic link: refused (exit 2, named), never followed, the target untouched
TEST_F(ReliabilityTest, ALockThatIsASymbolicLinkIsRefusedAndItsTargetUntouched) {
  const fs::path out = dir_ / "run", target = dir_ / "precious.txt";
  fs::create_directories(out);
  std::ofstream(target) << "do not touch";
  fs::create_symlink(target, out / ".lock");
  const CliResult r = RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("symbolic link"), std::string::npos) << r.output;
  EXPECT_EQ(ReadFile(target), "do not touch");
  EXPECT_TRUE(Visible(out).empty()) << "the refused run wrote into the directory";
  // the same for a frames directory
  const fs::path frames = dir_ / "frames";
  fs::create_directories(frames);
  fs::create_symlink(target, frames / ".lock");
  const CliResult f = RunCli("run " + Scene("smoke.yaml") + " --quiet --fps 5 --size 32x32" +
                             " --frames " + frames.string() + " --out " + (dir_ / "r2").string());
#ifdef REGIONTRACK_HAVE_RENDER
  EXPECT_EQ(f.status, 2) << f.output;
#endif
  EXPECT_EQ(ReadFile(target), "do not touch");
}

// SIGINT, SIGTERM and SIGHUP in the middle of a run (robots.csv, the video and frames being
// written): exit 128 + the signal, no temporary left, ffmpeg gone with it, the earlier video
// untouched, no partial frames.
TEST_F(ReliabilityTest, ACatchableSignalRemovesTheTemporariesAndExits128PlusIt) {
  const fs::path out = dir_ / "run";
  std::vector<std::pair<int, bool>> cases = {{SIGTERM, false}, {SIGINT, false}, {SIGHUP, false}};
#ifdef REGIONTRACK_HAVE_RENDER
  cases.push_back({SIGTERM, true});
#endif
  for (const auto& [signal_number, video] : cases) {
    SCOPED_TRACE(std::string(strsignal(signal_number)) + (video ? " with a video" : ""));
    const fs::path mp4 = dir_ / "v.mp4";
    std::ofstream(mp4) << "previous";
    std::vector<std::string> args = {"run",   Scene("smoke.yaml"), "--quiet", "--duration", "300",
                                     "--out", out.string()};
    if (video)
      for (const char* a : {"--fps", "5", "--size", "32x32", "--video"}) args.push_back(a);
    if (video) args.push_back(mp4.string());
    const fs::path frames = dir_ / "frames";
    if (video) args.insert(args.end(), {"--frames", frames.string()});
    const pid_t pid = Spawn(args);
    ASSERT_GT(pid, 0);
    int status = 0;
    // until robots.csv's temporary holds data (and ffmpeg has begun the video's)
    const bool ready = WaitUntil(
        pid,
        [&] {
          bool robots = false, mp4_temp = !video;
          std::error_code ec;
          for (const auto& e : fs::directory_iterator(out, ec)) {
            const std::string name = e.path().filename().string();
            if (name.rfind(".robots.csv.tmp-", 0) == 0 && fs::file_size(e.path(), ec) > 100000)
              robots = true;
          }
          for (const auto& e : fs::directory_iterator(dir_, ec))
            if (e.path().filename().string().rfind(".v.mp4.tmp-", 0) == 0 &&
                fs::file_size(e.path(), ec) > 0)
              mp4_temp = true;
          return robots && mp4_temp;
        },
        status);
    if (!ready) ::kill(pid, SIGKILL);
    ASSERT_TRUE(ready) << "the run ended before the test saw its temporaries: "
                       << ReadFile(dir_ / "spawned.log");
    ::kill(pid, signal_number);
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
    EXPECT_EQ(WEXITSTATUS(status), 128 + signal_number);
    EXPECT_FALSE(AnyTemporary(dir_)) << "a temporary was left behind";
    EXPECT_EQ(ReadFile(mp4), "previous");
    if (video) {
      ASSERT_TRUE(fs::is_directory(frames));
      EXPECT_TRUE(Visible(frames).empty()) << Visible(frames).size() << " partial frames left";
    }
    EXPECT_NE(RunCli("check " + out.string()).status, 0) << "the stopped run is not a whole one";
  }
}

// The same for a study: SIGTERM while `batch` runs exits 143 and leaves no temporary
TEST_F(ReliabilityTest, ACatchableSignalStopsABatchWith128PlusIt) {
  const fs::path study = dir_ / "study", yaml = dir_ / "study.yaml";
  std::ofstream(yaml) << "name: long\nbase: " << Scene("smoke.yaml")
                      << "\nruns: 2000\nseed: 3\nset:\n  duration: 1.0\n";
  const pid_t pid =
      Spawn({"batch", yaml.string(), "--quiet", "--jobs", "1", "--out", study.string()});
  ASSERT_GT(pid, 0);
  int status = 0;
  const bool ready = WaitUntil(
      pid,
      [&] {
        std::error_code ec;
        return fs::file_size(study / "journal.jsonl", ec) > 2000 && !ec;
      },
      status);
  if (!ready) ::kill(pid, SIGKILL);
  ASSERT_TRUE(ready) << ReadFile(dir_ / "spawned.log");
  ::kill(pid, SIGTERM);
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 143);
  EXPECT_FALSE(AnyTemporary(dir_));
}

// What SIGKILL leaves, the next run into the directory removes (the temporaries of processes
// that are gone; a live writer's are kept), and `check` reports any temporary it finds.
TEST_F(ReliabilityTest, TheNextRunRemovesADeadProcesssTemporariesAndCheckReportsThem) {
  const fs::path out = dir_ / "run";
  ASSERT_EQ(RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string()).status, 0);
  const std::string dead = ".robots.csv.tmp-" + std::to_string(DeadPid()) + "-0";
  const std::string alive = ".timeseries.csv.tmp-" + std::to_string(::getpid()) + "-7";
  std::ofstream(out / dead) << "left by a killed run";
  CliResult c = RunCli("check " + out.string());
  EXPECT_EQ(c.status, 1) << c.output;
  EXPECT_NE(c.output.find("partial"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find(dead), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("no longer running"), std::string::npos) << c.output;

  std::ofstream(out / alive) << "being written";
  ASSERT_EQ(RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string()).status, 0);
  EXPECT_FALSE(fs::exists(out / dead)) << "the dead process's temporary was not removed";
  EXPECT_TRUE(fs::exists(out / alive)) << "a live process's temporary was removed";
  fs::remove(out / alive);
  EXPECT_EQ(RunCli("check " + out.string()).status, 0);
#ifdef REGIONTRACK_HAVE_RENDER
  // a video's: next to the video, removed by the next run writing that video
  const std::string video_temp = ".v.mp4.tmp-" + std::to_string(DeadPid()) + "-3.mp4";
  std::ofstream(dir_ / video_temp) << "half a video";
  ASSERT_EQ(RunCli("run " + Scene("smoke.yaml") + " --quiet --fps 5 --size 32x32 --video " +
                   (dir_ / "v.mp4").string() + " --out " + out.string())
                .status,
            0);
  EXPECT_FALSE(fs::exists(dir_ / video_temp));
#endif
}

// `run --out` into a study directory is refused (exit 2), and nothing of the study changes
TEST_F(ReliabilityTest, ARunIntoAStudyDirectoryIsRefused) {
  const fs::path study = dir_ / "study", yaml = dir_ / "study.yaml";
  std::ofstream(yaml) << "name: small\nbase: " << Scene("smoke.yaml")
                      << "\nruns: 2\nseed: 3\nset:\n  duration: 0.2\n";
  const CliResult b =
      RunCli("batch " + yaml.string() + " --quiet --jobs 1 --out " + study.string());
  ASSERT_EQ(b.status, 0) << b.output;
  ASSERT_EQ(RunCli("check " + study.string()).status, 0);
  const std::string summary = ReadFile(study / "summary.json");
  const std::string manifest = ReadFile(study / "manifest.json");
  for (const std::string& extra : {std::string(""), " --frames " + study.string(),
                                   " --fps 5 --size 32x32 --video " + (study / "v.mp4").string()}) {
    SCOPED_TRACE(extra);
    const fs::path out = extra.empty() ? study : dir_ / "run";
    const CliResult r =
        RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + out.string() + extra);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("holds a study"), std::string::npos) << r.output;
    EXPECT_EQ(ReadFile(study / "summary.json"), summary);
    EXPECT_EQ(ReadFile(study / "manifest.json"), manifest);
    EXPECT_FALSE(AnyTemporary(study));
    EXPECT_EQ(RunCli("check " + study.string()).status, 0);
  }
  // the journal gone, the manifest still says it is a study's
  fs::remove(study / "journal.jsonl");
  EXPECT_EQ(RunCli("run " + Scene("smoke.yaml") + " --quiet --out " + study.string()).status, 2);
  EXPECT_EQ(ReadFile(study / "summary.json"), summary);
}

}  // namespace
