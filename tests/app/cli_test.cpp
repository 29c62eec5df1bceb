// The command line end to end: exit statuses, error messages, outputs, reproducibility.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/cli_util.h"

namespace {

namespace fs = std::filesystem;

using RunResult = rt::test::CliResult;
using rt::test::ReadFile;

RunResult RunCli(const std::string& args) { return rt::test::RunBinary(REGIONTRACK_BINARY, args); }

class CliTest : public rt::test::TempDirTest {
 protected:
  CliTest() : TempDirTest("regiontrack_cli_") {}
};

std::string Smoke() { return std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/smoke.yaml"; }

TEST_F(CliTest, VersionAndHelp) {
  const RunResult r = RunCli("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("regiontrack"), std::string::npos);
  EXPECT_EQ(RunCli("run --help").status, 0);
  EXPECT_EQ(RunCli("frobnicate").status, 2);
}

TEST_F(CliTest, ValidateDescribesAGoodScene) {
  const RunResult r = RunCli("validate " + Smoke());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("3 robots"), std::string::npos) << r.output;
}

TEST_F(CliTest, RunWritesEveryOutputAtomically) {
  const fs::path out = dir_ / "run";
  const RunResult r = RunCli("run " + Smoke() + " --quiet --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* name : {"summary.json", "timeseries.csv", "robots.csv", "scene.resolved.yaml"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos)
        << "temporary file left behind: " << entry.path();
  const std::string summary = ReadFile(out / "summary.json");
  for (const char* key : {"\"scene\"",
                          "\"controller\"",
                          "\"dim\"",
                          "\"n_robots\"",
                          "\"duration\"",
                          "\"dt\"",
                          "\"steps\"",
                          "\"seed\"",
                          "\"wall_seconds\"",
                          "\"realtime_factor\"",
                          "\"peak_tau_norm\"",
                          "\"time_all_inside\"",
                          "\"final_max_violation\"",
                          "\"min_sep_T\"",
                          "\"min_clearance_world\"",
                          "\"collision_steps\"",
                          "\"final_max_s\"",
                          "\"final_max_dzeta\"",
                          "\"success\"",
                          "\"failure_reason\""})
    EXPECT_NE(summary.find(key), std::string::npos) << key;
  const std::string header = ReadFile(out / "timeseries.csv").substr(0, 200);
  EXPECT_EQ(header.rfind("t,max_tau,mean_tau,max_violation", 0), 0u) << header;
}

TEST_F(CliTest, SameSceneAndSeedGiveIdenticalOutputsAndResolvedSceneRepeatsTheRun) {
  const fs::path a = dir_ / "a", b = dir_ / "b", c = dir_ / "c";
  ASSERT_EQ(RunCli("run " + Smoke() + " --quiet --out " + a.string()).status, 0);
  ASSERT_EQ(RunCli("run " + Smoke() + " --quiet --out " + b.string()).status, 0);
  EXPECT_EQ(ReadFile(a / "robots.csv"), ReadFile(b / "robots.csv"));
  EXPECT_EQ(ReadFile(a / "timeseries.csv"), ReadFile(b / "timeseries.csv"));
  // summary.json equal except the timing fields and the run id (unique to each run)
  auto strip = [](std::string text) {
    std::istringstream in(text);
    std::string line, out;
    bool in_stages = false;  // stage_seconds: {...} is wall time too
    while (std::getline(in, line)) {
      if (line.find("\"stage_seconds\"") != std::string::npos) in_stages = true;
      if (!in_stages && line.find("wall_seconds") == std::string::npos &&
          line.find("realtime_factor") == std::string::npos &&
          line.find("run_id") == std::string::npos)
        out += line + "\n";
      if (in_stages && line.find('}') != std::string::npos) in_stages = false;
    }
    return out;
  };
  EXPECT_EQ(strip(ReadFile(a / "summary.json")), strip(ReadFile(b / "summary.json")));
  // the resolved scene reproduces the run exactly
  ASSERT_EQ(
      RunCli("run " + (a / "scene.resolved.yaml").string() + " --quiet --out " + c.string()).status,
      0);
  EXPECT_EQ(ReadFile(a / "robots.csv"), ReadFile(c / "robots.csv"));
}

TEST_F(CliTest, AMeshScenesRunDirectoryCopiedElsewhereRepeatsTheRun) {
  // gate3d reads meshes/rock.obj next to it; its resolved scene carries the mesh inline
  const fs::path a = dir_ / "a", copy = dir_ / "elsewhere" / "copy", c = dir_ / "c";
  const std::string gate3d = std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/gate3d.yaml";
  ASSERT_EQ(RunCli("run " + gate3d + " --duration 0.5 --quiet --out " + a.string()).status, 0);
  fs::create_directories(copy.parent_path());
  fs::copy(a, copy, fs::copy_options::recursive);
  const RunResult r =
      RunCli("run " + (copy / "scene.resolved.yaml").string() + " --quiet --out " + c.string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* name : {"robots.csv", "timeseries.csv"})
    EXPECT_EQ(ReadFile(a / name), ReadFile(c / name)) << name;
  // and the resolved scene of the resolved scene is the same scene
  auto body = [](const std::string& text) { return text.substr(text.find("\nname:")); };
  EXPECT_EQ(body(ReadFile(a / "scene.resolved.yaml")), body(ReadFile(c / "scene.resolved.yaml")));
}

TEST_F(CliTest, OverridesAndControllerFlag) {
  const fs::path out = dir_ / "conv";
  const RunResult r =
      RunCli("run " + Smoke() + " --quiet --controller conventional --set duration=0.5 --out " +
             out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string summary = ReadFile(out / "summary.json");
  EXPECT_NE(summary.find("\"controller\": \"conventional\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"steps\": 500"), std::string::npos) << summary;
}

// A scene error names the file, line and column and the rule, exits 2, and writes nothing.
struct BadScene {
  const char* name;
  const char* replace;  // text in the smoke scene to replace
  const char* with;
  const char* expect;  // substring of the message (key path or rule)
};

class BadInput : public CliTest, public ::testing::WithParamInterface<BadScene> {};

TEST_P(BadInput, ExitsWithStatus2NamingTheLineAndKeyAndWritesNothing) {
  const BadScene& bad = GetParam();
  std::string text = ReadFile(Smoke());
  const size_t at = text.find(bad.replace);
  ASSERT_NE(at, std::string::npos) << "smoke.yaml no longer contains '" << bad.replace << "'";
  text.replace(at, std::string(bad.replace).size(), bad.with);
  const fs::path scene = Write("bad.yaml", text);
  const fs::path out = dir_ / "out";
  const RunResult r = RunCli("run " + scene.string() + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(scene.string() + ":"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(bad.expect), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out)) << "a rejected scene must write nothing";
}

INSTANTIATE_TEST_SUITE_P(
    Rules, BadInput,
    ::testing::Values(BadScene{"unknown_key", "dt:", "dtt:", "dtt"},
                      BadScene{"wrong_type", "duration: 2.0", "duration: two", "duration"},
                      BadScene{"missing_key", "duration: 2.0", "", "duration"},
                      BadScene{"dt_not_positive", "dt: 0.001", "dt: -0.001", "dt"},
                      BadScene{"r_not_below_R", "r: 0.3", "r: 0.9", "r"},
                      BadScene{"negative_mass", "mass: 1.5", "mass: -1.5", "mass"},
                      BadScene{"singular_transform", "scale: [1.0, 1.0]", "scale: [0.0, 1.0]",
                               "singular"},
                      BadScene{"too_close_in_T", "spacing: 1.0", "spacing: 0.25", "robots"},
                      BadScene{"physical_overlap", "radius: 0.1", "radius: 0.6", "overlap"}),
    [](const auto& info) { return std::string(info.param.name); });

#ifdef REGIONTRACK_HAVE_RENDER
// Off-screen frames at simulated times k / fps, whatever dt is: 2 s at 10 fps is frames 0..19.
TEST_F(CliTest, FramesAreWrittenAtKOverFpsWithoutADisplay) {
  const fs::path frames = dir_ / "frames";
  const RunResult r = RunCli("run " + Smoke() + " --quiet --fps 10 --size 320x240 --frames " +
                             frames.string() + " --out " + (dir_ / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  int count = 0;
  for (const auto& entry : fs::directory_iterator(frames))
    count += entry.path().extension() == ".png";
  EXPECT_EQ(count, 20);
  EXPECT_TRUE(fs::exists(frames / "frame_000000.png"));
  EXPECT_TRUE(fs::exists(frames / "frame_000019.png"));
  const std::string png = ReadFile(frames / "frame_000000.png");
  ASSERT_GT(png.size(), 24u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  // IHDR: width and height, big-endian, at bytes 16..23
  auto be32 = [&](size_t at) {
    return (static_cast<unsigned char>(png[at]) << 24) |
           (static_cast<unsigned char>(png[at + 1]) << 16) |
           (static_cast<unsigned char>(png[at + 2]) << 8) | static_cast<unsigned char>(png[at + 3]);
  };
  EXPECT_EQ(be32(16), 320u);
  EXPECT_EQ(be32(20), 240u);
}

// Frames and a video written into the run directory itself are that run's files: the manifest
// lists them, so `check` says ok (it said "mixed": not part of the run), and a changed frame
// is caught like any other output.
TEST_F(CliTest, FramesAndVideoInTheRunDirectoryAreInItsManifest) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out);  // --video's directory must exist
  const RunResult r =
      RunCli("run " + Smoke() + " --quiet --duration 0.5 --fps 10 --size 64x48 --frames " +
             out.string() + " --video " + (out / "run.mp4").string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(out / "frame_000004.png"));
  ASSERT_TRUE(fs::exists(out / "run.mp4"));
  const std::string manifest = ReadFile(out / "manifest.json");
  for (const char* name : {"frame_000000.png", "frame_000004.png", "run.mp4", "summary.json"})
    EXPECT_NE(manifest.find(name), std::string::npos) << name << " not in\n" << manifest;
  const RunResult check = RunCli("check " + out.string());
  EXPECT_EQ(check.status, 0) << check.output;
  EXPECT_NE(check.output.find(": ok"), std::string::npos) << check.output;
  {
    std::ofstream frame(out / "frame_000002.png", std::ios::binary | std::ios::app);
    frame << "x";
  }
  const RunResult changed = RunCli("check " + out.string());
  EXPECT_EQ(changed.status, 1) << changed.output;
  EXPECT_NE(changed.output.find("frame_000002.png"), std::string::npos) << changed.output;
  // frames in a directory of their own stay out of the run's manifest
  const fs::path other = dir_ / "other";
  const RunResult apart =
      RunCli("run " + Smoke() + " --quiet --duration 0.2 --fps 10 --size " + "64x48 --frames " +
             (dir_ / "frames").string() + " --out " + other.string());
  ASSERT_EQ(apart.status, 0) << apart.output;
  EXPECT_EQ(ReadFile(other / "manifest.json").find("frame_"), std::string::npos);
  EXPECT_EQ(RunCli("check " + other.string()).status, 0);
}

// ffmpeg failing at the end: the run's own outputs are committed with their manifest (check:
// ok), the run exits 1 naming the video, and no video (nor its temporary) is left in --out.
// --video under the name of one of the run's own files is refused before anything is written.
TEST_F(CliTest, AFailingVideoLeavesTheRunCompleteAndNoVideo) {
  const fs::path bin = dir_ / "bin", out = dir_ / "out";
  fs::create_directories(bin);
  fs::create_directories(out);
  {
    std::ofstream fake(bin / "ffmpeg");
    fake << "#!/bin/sh\ncat > /dev/null\nexit 1\n";
  }
  fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
  const std::string env = "PATH=" + bin.string() + ":\"$PATH\"";
  const RunResult r = rt::test::RunBinary(
      REGIONTRACK_BINARY,
      "run " + Smoke() + " --quiet --duration 0.3 --fps 10 --size 64x48 --frames " + out.string() +
          " --video " + (out / "run.mp4").string() + " --out " + out.string(),
      env);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("run.mp4"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "run.mp4"));
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_EQ(entry.path().filename().string().find(".run.mp4.tmp"), std::string::npos)
        << entry.path();
  const RunResult check = RunCli("check " + out.string());
  EXPECT_EQ(check.status, 0) << check.output;
  EXPECT_NE(ReadFile(out / "manifest.json").find("frame_000002.png"), std::string::npos);

  const fs::path fresh = dir_ / "fresh";
  fs::create_directories(fresh);
  for (const char* name : {"summary.json", "manifest.json", "robots.csv"}) {
    const RunResult bad = RunCli("run " + Smoke() + " --quiet --duration 0.1 --video " +
                                 (fresh / name).string() + " --out " + fresh.string());
    EXPECT_EQ(bad.status, 2) << name << ": " << bad.output;
    EXPECT_NE(bad.output.find("--video"), std::string::npos) << bad.output;
    EXPECT_TRUE(fs::is_empty(fresh)) << name;
  }
}

// The renderer is the module regiontrack_osmesa.so, loaded only when a run renders: without it a
// rendering run is exit 2 naming the file, with nothing written, and a plain run is unaffected.
TEST_F(CliTest, RenderingWithoutItsModuleIsExit2NamingTheFileAndWritesNothing) {
  const fs::path empty = dir_ / "no_modules";
  fs::create_directories(empty);
  const std::string env = "REGIONTRACK_MODULE_DIR=" + empty.string();
  const fs::path out = dir_ / "out", frames = dir_ / "frames";
  const RunResult r = rt::test::RunBinary(
      REGIONTRACK_BINARY,
      "run " + Smoke() + " --quiet --frames " + frames.string() + " --out " + out.string(), env);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find((empty / "regiontrack_osmesa.so").string()), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(frames));
  const RunResult plain = rt::test::RunBinary(
      REGIONTRACK_BINARY, "run " + Smoke() + " --quiet --out " + out.string(), env);
  EXPECT_EQ(plain.status, 0) << plain.output;
}
#endif

// Start-up: the binary maps neither libOSMesa (and with it libLLVM) nor Open MPI; both are
// modules loaded on use (app/common/module_loader.h).
TEST_F(CliTest, TheBinaryLinksNeitherOsmesaNorMpi) {
  const RunResult r = rt::test::RunBinary("ldd", REGIONTRACK_BINARY);
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_NE(r.output.find("libstdc++"), std::string::npos) << r.output;
  for (const char* library : {"libOSMesa", "libLLVM", "libGL", "libmpi", "libopen-pal"})
    EXPECT_EQ(r.output.find(library), std::string::npos) << library << " in\n" << r.output;
}

#ifdef REGIONTRACK_HAVE_RENDER
TEST_F(CliTest, VideoStreamsToFfmpegAndBadSizeIsAnInputError) {
  const fs::path video = dir_ / "smoke.mp4";
  const RunResult r = RunCli("run " + Smoke() + " --quiet --fps 10 --size 320x240 --video " +
                             video.string() + " --out " + (dir_ / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GT(fs::file_size(video), 1000u);
  const RunResult bad = RunCli("run " + Smoke() + " --quiet --size 320by240 --frames " +
                               (dir_ / "f").string() + " --out " + (dir_ / "out2").string());
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--size"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir_ / "out2"));
}
#endif

TEST_F(CliTest, ADivergingRunStopsWritesItsOutputsAndExits3) {
  // the region runs away at 200 m/s: the robots chase it out of the 50 m bounds
  const fs::path out = dir_ / "diverge";
  const RunResult r =
      RunCli("run " + Smoke() +
             " --quiet --set 'region.motion.origin=[{ramp: {initial: 0, rate: 200}}, 0]'"
             " --set monitor.bounds=50 --out " +
             out.string());
  EXPECT_EQ(r.status, 3) << r.output;
  const std::string summary = ReadFile(out / "summary.json");
  EXPECT_NE(summary.find("\"success\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("left the bounds"), std::string::npos) << summary;
}

}  // namespace

namespace {

// Per-stage wall time: summary.json's stage_seconds has every stage, and --profile prints them.
TEST_F(CliTest, ProfilePrintsTheStageTableAndSummaryHasStageSeconds) {
  const fs::path out = dir_ / "profiled";
  const RunResult r = RunCli("run " + Smoke() + " --quiet --profile --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string summary = ReadFile(out / "summary.json");
  const size_t stages = summary.find("\"stage_seconds\"");
  ASSERT_NE(stages, std::string::npos) << summary;
  for (const char* stage :
       {"controller", "adaptive_laws", "forces", "physics", "monitors", "metrics", "recording"}) {
    EXPECT_NE(summary.find(std::string("\"") + stage + "\"", stages), std::string::npos) << stage;
    EXPECT_NE(r.output.find(std::string("  ") + stage + " "), std::string::npos) << r.output;
  }
  EXPECT_NE(r.output.find("us per step"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("success"), std::string::npos) << "--quiet still hides the verdict";
}

}  // namespace

namespace {

// Numbers beyond the world bound (docs/reference/scenes.md, "World bounds") are scene errors at load:
// `validate` and `run` exit 2 naming file:line:column. A sphere at 1e300 crashed the run in
// FCL's broadphase; one of radius 1e160 across the path was invisible to every distance; an
// obstacle ramp at 1e308 m/s ran to exit 0 (exit 1 with --frames).
struct HugeObstacle {
  const char* name;
  const char* obstacle;  // the one entry of obstacles:
  const char* where;     // ":line:column: key path" of the error
};

class HugeObstacleInput : public CliTest, public ::testing::WithParamInterface<HugeObstacle> {};

TEST_P(HugeObstacleInput, ValidateAndRunExit2AtTheNumber) {
  const HugeObstacle& huge = GetParam();
  const fs::path scene =
      Write("huge.yaml", ReadFile(Smoke()) + "obstacles:\n  - " + huge.obstacle + "\n");
  const std::string at = scene.string() + huge.where;
  const RunResult validate = RunCli("validate " + scene.string());
  EXPECT_EQ(validate.status, 2) << validate.output;
  EXPECT_NE(validate.output.find(at), std::string::npos) << validate.output;
  EXPECT_NE(validate.output.find("must be within \u00b11e6"), std::string::npos) << validate.output;
  const fs::path out = dir_ / "out";
  // with --frames the run died mid-way (exit 1, no location): the scene loads before rendering
  const std::vector<std::string> runs = {"run " + scene.string() + " --quiet --out " + out.string(),
                                         "run " + scene.string() +
                                             " --quiet --fps 10 --size 64x48 --frames " +
                                             (dir_ / "frames").string() + " --out " + out.string()};
  for (const std::string& run : runs) {
    const RunResult r = RunCli(run);
    EXPECT_EQ(r.status, 2) << run << "\n" << r.output;
    EXPECT_NE(r.output.find(at), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << "a rejected scene must write nothing";
    EXPECT_FALSE(fs::exists(dir_ / "frames")) << "a rejected scene must write nothing";
  }
}

INSTANTIATE_TEST_SUITE_P(
    WorldBound, HugeObstacleInput,
    ::testing::Values(HugeObstacle{"far_sphere", "{shape: sphere, center: [1e300, 0], radius: 1.0}",
                                   ":40:30: obstacles.0.center.0"},
                      HugeObstacle{"huge_sphere",
                                   "{shape: sphere, center: [0, 1e160], radius: 1e160}",
                                   ":40:33: obstacles.0.center.1"},
                      HugeObstacle{"fast_ramp",
                                   "{shape: sphere, center: [0, 5], radius: 0.5, motion: {origin: "
                                   "[{ramp: {rate: 1e308}}, 0]}}",
                                   ":40:82: obstacles.0.motion.origin.0.ramp.rate"}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace

namespace {

// Load warnings, printed by validate and run: an obstacle that moves farther
// in one step than the robots' radius (10 m a step here) can pass through robots unseen, and
// freeze_adaptation without any max_force never acts.
TEST_F(CliTest, TunnellingObstaclesAndAnIdleSaturationModeAreWarnedOf) {
  const fs::path scene = Write(
      "fast.yaml", ReadFile(Smoke()) +
                       "obstacles:\n  - {shape: sphere, center: [-2, 5], radius: 0.3, motion: "
                       "{origin: [0, {ramp: {rate: 10000}}]}}\n");
  const std::string tunnel = "obstacle 0 (sphere) moves up to 10 m in one step";
  const std::string idle = "freeze_adaptation but no robot has robots.max_force";
  const RunResult validate =
      RunCli("validate " + scene.string() + " --set controller.saturation=freeze_adaptation");
  EXPECT_EQ(validate.status, 0) << validate.output;
  EXPECT_NE(validate.output.find("warning: " + tunnel), std::string::npos) << validate.output;
  EXPECT_NE(validate.output.find("more than the robots' radius 0.1 m"), std::string::npos)
      << validate.output;
  EXPECT_NE(validate.output.find("warning: controller.saturation is " + idle), std::string::npos)
      << validate.output;
  const fs::path out = dir_ / "out";
  const RunResult run = RunCli("run " + scene.string() +
                               " --set controller.saturation=freeze_adaptation"
                               " --duration 0.01 --out " +
                               out.string());
  EXPECT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("warning: " + tunnel), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(idle), std::string::npos) << run.output;
  // a thin box at 50 m/s: 0.05 m a step, less than the robots' radius, more than its 0.02 m
  const RunResult thin = RunCli(
      "validate " + scene.string() +
      " --set 'obstacles.0={shape: box, center: [-2, 5], half_extents: [0.5, 0.01], rotation: "
      "0.3, motion: {origin: [0, {ramp: {rate: 50}}]}}'");
  EXPECT_EQ(thin.status, 0) << thin.output;
  EXPECT_NE(thin.output.find("warning: obstacle 0 (box) moves up to 0.05 m in one step"),
            std::string::npos)
      << thin.output;
  EXPECT_NE(thin.output.find("more than its own smallest size 0.02 m"), std::string::npos)
      << thin.output;
  // 0.1 m a step is not more than the radius; a max_force makes the mode act: no warnings
  const RunResult slow = RunCli("validate " + scene.string() +
                                " --set obstacles.0.motion.origin.1.ramp.rate=100"
                                " --set controller.saturation=freeze_adaptation"
                                " --set robots.max_force=5");
  EXPECT_EQ(slow.status, 0) << slow.output;
  EXPECT_EQ(slow.output.find("warning:"), std::string::npos) << slow.output;
}

}  // namespace
