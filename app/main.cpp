// regiontrack: command-line scenario runner.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "app/embedded_scenes.h"
#include "app/run_outputs.h"
#include "app/scene_checks.h"
#include "app/simulation.h"
#include "scenes/scene_loader.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitError = 1;     // I/O or internal error
constexpr int kExitBadInput = 2;  // scene or command-line error; nothing written
constexpr int kExitStopped = 3;   // the run diverged or hit a safety stop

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
  bool quiet = false, no_robots_csv = false;

  CLI::App* run = app.add_subcommand("run", "run a scene and write a run directory");
  run->add_option("scene", scene_path, "scene YAML (default: the built-in paper2d scene)");
  run->add_option("--out", out_dir, "output directory (default runs/<scene>-<controller>)");
  run->add_option("--controller", controller, "proposed | conventional")
      ->check(CLI::IsMember({"proposed", "conventional"}));
  run->add_option("--set", overrides, "override a scene key: key.path=value (YAML value)");
  run->add_option("--duration", duration, "override the duration (s)");
  run->add_flag("--quiet", quiet, "print nothing but errors");
  run->add_flag("--no-robots-csv", no_robots_csv, "skip the per-robot CSV (large swarms)");

  std::string validate_path;
  std::vector<std::string> validate_overrides;
  CLI::App* validate = app.add_subcommand("validate", "check a scene and describe it");
  validate->add_option("scene", validate_path, "scene YAML")->required();
  validate->add_option("--set", validate_overrides, "override a scene key: key.path=value");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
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
    if (duration > 0.0) overrides.push_back("duration=" + std::to_string(duration));
    const rt::Scene scene = Load(scene_path, overrides);
    const std::string kind = rt::ControllerName(scene.controller.kind);
    if (out_dir.empty()) out_dir = "runs/" + scene.name + "-" + kind;
    if (!quiet) {
      std::cout << rt::DescribeScene(scene);
      for (const std::string& w : rt::SceneWarnings(scene)) std::cout << "  warning: " << w << "\n";
      std::cout.flush();
    }

    rt::RunRecorder recorder(out_dir, scene, !no_robots_csv);
    rt::ProgressLine progress(scene, !quiet);
    const rt::RunSummary summary = rt::RunScene(scene, {&recorder, &progress});
    recorder.Finish(summary);
    if (!quiet) std::cout << rt::Verdict(summary, out_dir);
    return summary.completed ? kExitOk : kExitStopped;
  } catch (const rt::SceneError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitError;
  }
}
