// regiontrack: command-line scenario runner.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli/embedded_scenes.h"
#include "app/common/exit_status.h"
#include "app/study/batch.h"
#ifdef REGIONTRACK_HAVE_RENDER
#include "app/output/frame_recorder.h"
#endif
#include "app/output/run_outputs.h"
#include "app/sim/scene_checks.h"
#include "app/sim/simulation.h"
#include "scenes/scene_loader.h"

namespace {

using rt::kExitBadInput;
using rt::kExitError;
using rt::kExitOk;
using rt::kExitStopped;

rt::Scene Load(const std::string& path, const std::vector<std::string>& overrides) {
  if (path.empty())
    return rt::LoadSceneString(rt::kEmbeddedPaper2d, "<built-in scenes/paper2d.yaml>", overrides);
  return rt::LoadSceneFile(path, overrides);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"regiontrack: multi-robot region tracking simulator (Fu, Lv & Yu 2023)"};
  app.set_version_flag("--version", std::string("regiontrack ") + REGIONTRACK_VERSION);
  app.require_subcommand(1);

  std::string scene_path, out_dir, controller;
  std::vector<std::string> overrides;
  double duration = 0.0;
  bool quiet = false, no_robots_csv = false, profile = false;

  CLI::App* run = app.add_subcommand("run", "run a scene and write a run directory");
  run->add_option("scene", scene_path, "scene YAML (default: the built-in paper2d scene)");
  run->add_option("--out", out_dir, "output directory (default runs/<scene>-<controller>)");
  run->add_option("--controller", controller, "proposed | conventional")
      ->check(CLI::IsMember({"proposed", "conventional"}));
  run->add_option("--set", overrides, "override a scene key: key.path=value (YAML value)");
  run->add_option("--duration", duration, "override the duration (s)");
  run->add_flag("--quiet", quiet, "print nothing but errors");
  run->add_flag("--no-robots-csv", no_robots_csv, "skip the per-robot CSV (large swarms)");
  run->add_flag("--profile", profile, "print the wall time of each stage of the step");
  std::string frames_dir, video_path, size = "1280x720";
  double fps = 30.0;
  run->add_option("--frames", frames_dir, "write off-screen frames frame_000000.png ... to DIR");
  run->add_option("--video", video_path, "stream frames to ffmpeg: H.264 MP4 FILE");
  run->add_option("--fps", fps, "frames per simulated second (default 30)")
      ->check(CLI::PositiveNumber);
  run->add_option("--size", size, "frame size WIDTHxHEIGHT (default 1280x720)");

  std::string validate_path;
  std::vector<std::string> validate_overrides;
  CLI::App* validate = app.add_subcommand("validate", "check a scene and describe it");
  validate->add_option("scene", validate_path, "scene YAML")->required();
  validate->add_option("--set", validate_overrides, "override a scene key: key.path=value");

  rt::BatchOptions batch_options;
  int64_t batch_runs = 0;
  CLI::App* batch =
      app.add_subcommand("batch", "run a Monte-Carlo study (threads; MPI under mpirun)");
  batch->add_option("study", batch_options.study_path, "study YAML")->required();
  batch->add_option("--runs", batch_runs, "override the study's number of runs")
      ->check(CLI::PositiveNumber);
  batch->add_option("--jobs", batch_options.jobs, "threads per process (default: every core)")
      ->check(CLI::PositiveNumber);
  batch->add_option("--out", batch_options.out_dir, "output directory (default runs/study-<name>)");
  batch->add_flag("--resume", batch_options.resume, "continue the study in --out from its journal");
  batch->add_flag("--quiet", batch_options.quiet, "print nothing but errors");
  batch->add_flag("--dry-run", batch_options.dry_run,
                  "check the study, print its cells and the number of simulations; run nothing");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  if (*batch) {
    if (batch_runs > 0) batch_options.runs = batch_runs;
    return rt::RunBatchCommand(batch_options);
  }

  try {
    if (*validate) {
      const rt::Scene scene = Load(validate_path, validate_overrides);
      std::cout << rt::DescribeScene(scene);
      for (const std::string& w : rt::SceneWarnings(scene)) std::cout << "  warning: " << w << "\n";
      std::cout << "ok\n";
      return kExitOk;
    }

    if (!controller.empty()) overrides.push_back("controller.type=" + controller);
    if (duration > 0.0) overrides.push_back(fmt::format("duration={}", duration));
    const rt::Scene scene = Load(scene_path, overrides);
    const std::string kind = rt::ControllerName(scene.controller.kind);
    if (out_dir.empty()) out_dir = "runs/" + scene.name + "-" + kind;
    if (!quiet) {
      std::cout << rt::DescribeScene(scene);
      for (const std::string& w : rt::SceneWarnings(scene)) std::cout << "  warning: " << w << "\n";
      std::cout.flush();
    }

    std::vector<rt::RunObserver*> observers;
#ifdef REGIONTRACK_HAVE_RENDER
    std::unique_ptr<rt::FrameRecorder> frames;
    if (!frames_dir.empty() || !video_path.empty()) {
      rt::FrameOptions options;
      options.frames_dir = frames_dir;
      options.video_path = video_path;
      options.fps = fps;
      char x = 0;
      std::istringstream in(size);
      if (!(in >> options.width >> x >> options.height) || x != 'x' || !in.eof()) {
        std::cerr << "error: --size must be WIDTHxHEIGHT, e.g. 1280x720, not '" << size << "'\n";
        return kExitBadInput;
      }
      frames = std::make_unique<rt::FrameRecorder>(scene, options);
      observers.push_back(frames.get());
    }
#else
    if (!frames_dir.empty() || !video_path.empty()) {
      std::cerr << "error: this regiontrack was built without render/ (REGIONTRACK_BUILD_RENDER)\n";
      return kExitBadInput;
    }
#endif
    rt::RunRecorder recorder(out_dir, scene, !no_robots_csv);
    rt::RunProgress progress(scene, !quiet);
    observers.push_back(&recorder);
    observers.push_back(&progress);
    const rt::RunSummary summary = rt::RunScene(scene, observers);
    recorder.Finish(summary);
    if (!quiet) std::cout << rt::Verdict(summary, out_dir);
    if (profile) std::cout << rt::StageTable(summary);
#ifdef REGIONTRACK_HAVE_RENDER
    if (frames) {
      frames->Finish();
      if (!quiet)
        std::cout << fmt::format("  rendered {} frames ({}) at {:.1f} frames per second{}{}\n",
                                 frames->frames(), size,
                                 frames->frames() / std::max(frames->render_seconds(), 1e-9),
                                 frames_dir.empty() ? "" : ", in " + frames_dir,
                                 video_path.empty() ? "" : ", video " + video_path);
    }
#endif
    return summary.completed ? kExitOk : kExitStopped;
  } catch (const rt::SceneError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitError;
  }
}
