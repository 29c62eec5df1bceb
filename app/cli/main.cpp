// regiontrack: the command line, a thin wiring layer: DeclareCommands parses, one function per
// command (Check, Batch, Validate, Run) wires the parts, WithExitStatus maps errors to statuses.
#include <fmt/format.h>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/cli/embedded_scenes.h"
#include "app/common/exit_status.h"
#include "app/common/module_loader.h"
#include "app/common/option_bounds.h"
#include "app/common/output_writer.h"
#include "app/common/signal_cleanup.h"
#include "app/study/batch.h"
#include "app/study/journal.h"
#ifdef REGIONTRACK_HAVE_RENDER
#include "app/output/frame_recorder.h"
#include "app/output/frame_renderer.h"
#endif
#include "app/output/run_outputs.h"
#include "app/sim/scene_checks.h"
#include "app/sim/simulation.h"
#include "core/environment.h"
#include "scenes/scene_loader.h"

namespace {

using rt::kExitBadInput;
using rt::kExitError;
using rt::kExitOk;
using rt::kExitStopped;

/// A bad command-line value: "--option: rule (got 'value')", exit 2, nothing written.
class OptionError : public std::runtime_error {
 public:
  OptionError(const std::string& option, const std::string& rule, const std::string& value)
      : std::runtime_error(option + ": " + rule + " (got '" + value + "')") {}
};

// Bounds of the command-line values (README, "Reliability").
using rt::kMaxFrameSide;  // pixels per side (app/common/option_bounds.h)
using rt::kMinFrameSide;
constexpr double kMaxFps = 1000.0;        // frames per simulated second
constexpr double kMaxFrames = 1e6;        // frames in one run
constexpr int64_t kMaxRuns = 1000000000;  // runs of a study (--runs)

/// A whole-string decimal number (strtod: also "nan", "inf", which the callers refuse).
std::optional<double> ParseDouble(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text.front()))) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return std::nullopt;
  return value;
}

/// A whole-string decimal integer without sign characters or overflow.
std::optional<int64_t> ParseInteger(const std::string& text) {
  if (text.empty() || text.size() > 18) return std::nullopt;  // < 10^18: never overflows
  int64_t value = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + (c - '0');
  }
  return value;
}

double PositiveFinite(const std::string& option, const std::string& text, double max) {
  const std::optional<double> v = ParseDouble(text);
  const std::string rule = std::isfinite(max)
                               ? fmt::format("must be a finite number in (0, {}]", max)
                               : std::string("must be a finite number > 0");
  if (!v || !std::isfinite(*v) || !(*v > 0.0) || *v > max) throw OptionError(option, rule, text);
  return *v;
}

int64_t IntegerIn(const std::string& option, const std::string& text, int64_t min, int64_t max,
                  const std::string& why = "") {
  const std::optional<int64_t> v = ParseInteger(text);
  if (!v || *v < min || *v > max)
    throw OptionError(option, fmt::format("must be an integer in [{}, {}]{}", min, max, why), text);
  return *v;
}

/// --size WIDTHxHEIGHT, each side in [16, 8192] pixels.
std::pair<int, int> ParseSize(const std::string& text) {
  const size_t x = text.find('x');
  const std::string rule = fmt::format("must be WIDTHxHEIGHT, each an integer in [{}, {}] pixels",
                                       kMinFrameSide, kMaxFrameSide);
  if (x == std::string::npos) throw OptionError("--size", rule, text);
  const std::optional<int64_t> w = ParseInteger(text.substr(0, x));
  const std::optional<int64_t> h = ParseInteger(text.substr(x + 1));
  if (!w || !h || *w < kMinFrameSide || *w > kMaxFrameSide || *h < kMinFrameSide ||
      *h > kMaxFrameSide)
    throw OptionError("--size", rule, text);
  return {static_cast<int>(*w), static_cast<int>(*h)};
}

/// The --video target: not a directory, its directory exists and is writable.
void CheckVideoTarget(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw OptionError("--video", "must name a file, not a directory", path);
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec))
    throw OptionError("--video", "the directory " + dir.string() + " must exist", path);
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw OptionError("--video", "the directory " + dir.string() + " must be writable", path);
}

/// `regiontrack check RUN_DIR`: 0 ok, 1 partial or mixed, 2 not a directory.
int CheckCommand(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    std::cerr << "error: " << dir << " is not a directory\n";
    return kExitBadInput;
  }
  // a study's journal is read line by line too: every record's seal and fields
  const rt::RunDirectoryCheck check =
      rt::CheckRunDirectory(dir, [](const std::filesystem::path& journal) {
        std::vector<std::string> problems;
        std::error_code status_error;
        // a journal that is no regular file is already a problem of the manifest's (never read)
        if (std::filesystem::symlink_status(journal, status_error).type() !=
            std::filesystem::file_type::regular)
          return problems;
        try {
          const rt::JournalContents contents = rt::ReadJournal(journal);
          if (!contents.problem.empty())
            problems.push_back(journal.string() + ":" + std::to_string(contents.problem_line) +
                               ": " + contents.problem);
        } catch (const std::exception& e) {
          problems.push_back(journal.string() + ": " + e.what());
        }
        return problems;
      });
  const char* state = check.state == rt::RunDirectoryState::kOk        ? "ok"
                      : check.state == rt::RunDirectoryState::kPartial ? "partial"
                                                                       : "mixed";
  std::cout << dir << ": " << state;
  if (!check.run_id.empty()) std::cout << " (run " << check.run_id << ")";
  std::cout << "\n";
  for (const std::string& p : check.problems) std::cout << "  " << p << "\n";
  return check.state == rt::RunDirectoryState::kOk ? kExitOk : kExitError;
}

rt::Scene Load(const std::string& path, const std::vector<std::string>& overrides) {
  if (path.empty())
    return rt::LoadSceneString(rt::kEmbeddedPaper2d, "<built-in scenes/paper2d.yaml>", overrides);
  return rt::LoadSceneFile(path, overrides);
}

/// Everything the command line says, as given (validated by the commands).
struct CommandLine {
  // run
  std::string scene_path, out_dir, controller, duration;
  std::vector<std::string> overrides;
  bool quiet = false, no_robots_csv = false, profile = false, plain_bullet = false;
  std::string frames_dir, video_path, size = "1280x720", fps = "30";
  // validate
  std::string validate_path;
  std::vector<std::string> validate_overrides;
  // check
  std::string check_dir;
  // batch
  rt::BatchOptions batch;
  std::string batch_runs, batch_jobs;
};

struct Subcommands {
  CLI::App *run, *validate, *check, *batch;
};

Subcommands DeclareCommands(CLI::App& app, CommandLine& cl) {
  app.set_version_flag("--version", std::string("regiontrack ") + REGIONTRACK_VERSION);
  app.require_subcommand(1);

  CLI::App* run = app.add_subcommand("run", "run a scene and write a run directory");
  run->add_option("scene", cl.scene_path, "scene YAML (default: the built-in paper2d scene)");
  run->add_option("--out", cl.out_dir, "output directory (default runs/<scene>-<controller>)");
  run->add_option("--controller", cl.controller, "proposed | conventional")
      ->check(CLI::IsMember({"proposed", "conventional"}));
  run->add_option("--set", cl.overrides, "override a scene key: key.path=value (YAML value)");
  run->add_option("--duration", cl.duration, "override the duration (s)");
  run->add_flag("--quiet", cl.quiet, "print nothing but errors");
  run->add_flag("--no-robots-csv", cl.no_robots_csv, "skip the per-robot CSV (large swarms)");
  run->add_flag("--profile", cl.profile, "print the wall time of each stage of the step");
  run->add_flag("--plain-bullet", cl.plain_bullet,
                "step Bullet through its own loops only, without the fast path (same results)");
  run->add_option("--frames", cl.frames_dir, "write off-screen frames frame_000000.png ... to DIR");
  run->add_option("--video", cl.video_path, "stream frames to ffmpeg: H.264 MP4 FILE");
  run->add_option("--fps", cl.fps, "frames per simulated second (default 30, at most 1000)");
  run->add_option("--size", cl.size,
                  "frame size WIDTHxHEIGHT, 16..8192 per side (default 1280x720)");

  CLI::App* validate = app.add_subcommand("validate", "check a scene and describe it");
  validate->add_option("scene", cl.validate_path, "scene YAML")->required();
  validate->add_option("--set", cl.validate_overrides, "override a scene key: key.path=value");

  CLI::App* check = app.add_subcommand(
      "check", "check that a run or study directory is one complete run (ok / partial / mixed)");
  check->add_option("dir", cl.check_dir, "run or study directory")->required();

  CLI::App* batch =
      app.add_subcommand("batch", "run a Monte-Carlo study (threads; MPI under mpirun)");
  batch->add_option("study", cl.batch.study_path, "study YAML")->required();
  batch->add_option("--runs", cl.batch_runs, "override the study's number of runs (1..1e9)");
  batch->add_option("--jobs", cl.batch_jobs,
                    "threads per process (default: every core; at most 4 x the cores)");
  batch->add_option("--out", cl.batch.out_dir, "output directory (default runs/study-<name>)");
  batch->add_flag("--resume", cl.batch.resume, "continue the study in --out from its journal");
  batch->add_flag("--quiet", cl.batch.quiet, "print nothing but errors");
  batch->add_flag("--dry-run", cl.batch.dry_run,
                  "check the study, print its cells and the number of simulations; run nothing");
  return {run, validate, check, batch};
}

/// `regiontrack batch`: --runs and --jobs checked here, the rest in app/study.
int BatchCommand(CommandLine& cl) {
  try {
    if (!cl.batch_runs.empty()) cl.batch.runs = IntegerIn("--runs", cl.batch_runs, 1, kMaxRuns);
    if (!cl.batch_jobs.empty())
      cl.batch.jobs = static_cast<int>(IntegerIn(
          "--jobs", cl.batch_jobs, 1, rt::MaxThreads(),
          fmt::format(" ({} x the {} cores of this machine)", rt::kThreadsPerCore, rt::Cores())));
  } catch (const OptionError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  return rt::RunBatchCommand(cl.batch);
}

void PrintDescription(const rt::Scene& scene) {
  std::cout << rt::DescribeScene(scene);
  for (const std::string& w : rt::SceneWarnings(scene)) std::cout << "  warning: " << w << "\n";
}

/// `regiontrack validate`.
int ValidateCommand(const CommandLine& cl) {
  PrintDescription(Load(cl.validate_path, cl.validate_overrides));
  std::cout << "ok\n";
  return kExitOk;
}

/// What `run` renders, checked before the scene is loaded.
struct FrameRequest {
  bool rendering = false;
  double fps = 0.0;
  std::pair<int, int> size;
};

FrameRequest CheckFrameOptions(const CommandLine& cl) {
  FrameRequest request;
  request.rendering = !cl.frames_dir.empty() || !cl.video_path.empty();
  request.fps = PositiveFinite("--fps", cl.fps, kMaxFps);
  request.size = ParseSize(cl.size);
  if (!cl.video_path.empty()) CheckVideoTarget(cl.video_path);
  return request;
}

/// The scene overrides of `run`: --set, then --controller and --duration.
std::vector<std::string> RunOverrides(const CommandLine& cl) {
  std::vector<std::string> overrides = cl.overrides;
  if (!cl.controller.empty()) overrides.push_back("controller.type=" + cl.controller);
  if (!cl.duration.empty())
    overrides.push_back(fmt::format(
        "duration={}",
        PositiveFinite("--duration", cl.duration, std::numeric_limits<double>::infinity())));
  return overrides;
}

/// The frame count within bounds, and the renderer's module loadable before anything is
/// written (a missing one is exit 2, nothing written). False: built without render/.
bool CanRender(const CommandLine& cl, const FrameRequest& request, const rt::Scene& scene) {
  if (!request.rendering) return true;
  if (scene.duration * request.fps + 1.0 > kMaxFrames)
    throw OptionError("--fps",
                      fmt::format("duration x fps must give at most {} frames (duration {} s)",
                                  kMaxFrames, scene.duration),
                      cl.fps);
#ifdef REGIONTRACK_HAVE_RENDER
  rt::LoadModuleSymbol(rt::kFrameRendererModule, rt::kFrameRendererFactory, false,
                       "the OSMesa renderer");
  return true;
#else
  std::cerr << "error: this regiontrack was built without render/ (REGIONTRACK_BUILD_RENDER)\n";
  return false;
#endif
}

/// --video lies directly in --out (an --out not created yet holds nothing: false).
bool VideoInRunDirectory(const CommandLine& cl) {
  if (cl.video_path.empty()) return false;
  std::error_code ec;
  return std::filesystem::equivalent(std::filesystem::absolute(cl.video_path).parent_path(),
                                     cl.out_dir, ec);
}

#ifdef REGIONTRACK_HAVE_RENDER
std::unique_ptr<rt::FrameRecorder> MakeFrameRecorder(const CommandLine& cl,
                                                     const FrameRequest& request,
                                                     const rt::Scene& scene) {
  rt::FrameOptions options;
  options.frames_dir = cl.frames_dir;
  options.video_path = cl.video_path;
  std::error_code same_ec;  // --frames into --out: the run's lock covers it
  options.frames_dir_locked =
      !cl.frames_dir.empty() && std::filesystem::equivalent(cl.frames_dir, cl.out_dir, same_ec);
  options.video_in_run_dir = VideoInRunDirectory(cl);
  options.fps = request.fps;
  options.width = request.size.first;
  options.height = request.size.second;
  return std::make_unique<rt::FrameRecorder>(scene, options);
}

void PrintFrames(const CommandLine& cl, const rt::FrameRecorder& frames) {
  std::cout << fmt::format("  rendered {} frames ({}) at {:.1f} frames per second{}{}\n",
                           frames.frames(), cl.size,
                           frames.frames() / std::max(frames.render_seconds(), 1e-9),
                           cl.frames_dir.empty() ? "" : ", in " + cl.frames_dir,
                           cl.video_path.empty() ? "" : ", video " + cl.video_path);
}
#endif

/// --video inside --out must not take the name of one of the run's own files (the manifest
/// would list one name twice, or the video would overwrite the run's output).
void CheckVideoIsNotARunFile(const CommandLine& cl) {
  if (!VideoInRunDirectory(cl)) return;
  const std::filesystem::path file = std::filesystem::path(cl.video_path).filename();
  for (const char* name : rt::kRunFileNames)
    if (file == name)
      throw OptionError("--video", std::string("must not be the run's own ") + name + " in --out",
                        cl.video_path);
}

/// Nothing of `run` (its files, frames, a video) goes into a study directory.
void CheckNotIntoAStudy(const CommandLine& cl) {
  rt::RefuseStudyDirectory(cl.out_dir, "--out");
  if (!cl.frames_dir.empty()) rt::RefuseStudyDirectory(cl.frames_dir, "--frames");
  if (!cl.video_path.empty()) {
    const std::filesystem::path dir = std::filesystem::path(cl.video_path).parent_path();
    rt::RefuseStudyDirectory(dir.empty() ? std::filesystem::path(".") : dir, "--video");
  }
}

/// `regiontrack run`: options, scene, observers (frames, run directory, progress), the run,
/// the verdict. Exit 0 completed, 3 stopped; 2 for --out (or --frames, --video's directory)
/// in a study directory, nothing written.
int RunCommand(CommandLine cl) {
  const std::vector<std::string> overrides = RunOverrides(cl);
  const FrameRequest request = CheckFrameOptions(cl);
  const rt::Scene scene = Load(cl.scene_path, overrides);
  if (!CanRender(cl, request, scene)) return kExitBadInput;
  if (cl.out_dir.empty())
    cl.out_dir = "runs/" + scene.name + "-" + rt::ControllerName(scene.controller.kind);
  CheckVideoIsNotARunFile(cl);
  CheckNotIntoAStudy(cl);
  if (!cl.quiet) {
    PrintDescription(scene);
    std::cout.flush();
  }

  std::vector<rt::RunObserver*> observers;
  // locks the run directory first: a second process writing it is refused before any work
  rt::RunRecorder recorder(cl.out_dir, scene, !cl.no_robots_csv);
#ifdef REGIONTRACK_HAVE_RENDER
  std::unique_ptr<rt::FrameRecorder> frames;
  if (request.rendering) {
    frames = MakeFrameRecorder(cl, request, scene);
    observers.push_back(frames.get());
  }
#endif
  rt::RunProgress progress(scene, !cl.quiet);
  observers.push_back(&recorder);
  observers.push_back(&progress);
  rt::SimulationOptions sim_options;
  sim_options.bullet_fast_path = !cl.plain_bullet;
  const rt::RunSummary summary = rt::RunScene(scene, observers, sim_options);
  // the video is closed first (ffmpeg's status) and renamed into place together with the run's
  // own files, once they are all on disk; frames and a video in the run directory go into its
  // manifest. Should the video fail, the run's own outputs are still committed (exit 1 after).
  std::exception_ptr render_error;
  std::function<std::vector<rt::FileDigest>()> commit_rendered;
#ifdef REGIONTRACK_HAVE_RENDER
  if (frames) {
    try {
      frames->Close();
    } catch (...) {
      render_error = std::current_exception();
    }
    commit_rendered = [&]() {
      if (!render_error) try {
          frames->Commit();
        } catch (...) {
          render_error = std::current_exception();
        }
      return frames->run_directory_files();
    };
  }
#endif
  recorder.Finish(summary, commit_rendered);
#ifdef REGIONTRACK_HAVE_RENDER
  if (frames) frames->KeepFrames();  // else a failed run removes the frames it wrote
#endif
  if (!cl.quiet) std::cout << rt::Verdict(summary, cl.out_dir);
  if (cl.profile) std::cout << rt::StageTable(summary);
  if (render_error) std::rethrow_exception(render_error);
#ifdef REGIONTRACK_HAVE_RENDER
  if (frames && !cl.quiet) PrintFrames(cl, *frames);
#endif
  return summary.completed ? kExitOk : kExitStopped;
}

/// Runs a command, mapping its exceptions to exit statuses: 2 bad input (scene, option, a
/// locked output directory, a module that cannot be loaded), 1 anything else.
template <typename Command>
int WithExitStatus(Command&& command) {
  try {
    return command();
  } catch (const rt::SceneError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const OptionError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const rt::OutputDirectoryError& e) {  // locked, a study's, a lock that is a link
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const rt::ModuleError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const rt::EnvironmentError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitError;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"regiontrack: multi-robot region tracking simulator (Fu, Lv & Yu 2023)"};
  CommandLine cl;
  const Subcommands commands = DeclareCommands(app, cl);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  // SIGINT, SIGTERM, SIGHUP remove this process's temporaries and exit 128 + the signal
  rt::InstallSignalCleanup();
  if (*commands.check) return CheckCommand(cl.check_dir);
  if (*commands.batch) return WithExitStatus([&] { return BatchCommand(cl); });
  if (*commands.validate) return WithExitStatus([&] { return ValidateCommand(cl); });
  return WithExitStatus([&] { return RunCommand(cl); });
}
