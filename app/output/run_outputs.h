#pragma once
/// The run directory: timeseries.csv, robots.csv, region.csv (2D), summary.json,
/// scene.resolved.yaml.
///
/// Every file goes through the one output writer (app/common/output_writer.h): a unique
/// temporary name, every write checked, fsynced, renamed into place only once every file of
/// the run is on disk; the directory is locked while the run writes it, summary.json carries
/// the run id and manifest.json (written last) lists every file with its size and SHA-256.
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "app/common/output_writer.h"
#include "app/common/progress_line.h"
#include "app/output/csv_text.h"
#include "app/sim/simulation.h"

namespace rt {

/// The files of a run directory (RunRecorder writes them; the manifest and the lock come from
/// app/common/output_writer.h).
namespace run_files {
inline constexpr const char* kTimeseries = "timeseries.csv";
inline constexpr const char* kRobots = "robots.csv";
inline constexpr const char* kRegion = "region.csv";
inline constexpr const char* kResolvedScene = "scene.resolved.yaml";
inline constexpr const char* kSummary = "summary.json";
}  // namespace run_files

/// The names of the files a run directory holds besides any frames or video: what another
/// output (`--video`) must not be called there.
inline constexpr const char* kRunFileNames[] = {
    run_files::kTimeseries, run_files::kRobots, run_files::kRegion, run_files::kResolvedScene,
    run_files::kSummary,    kManifestName,      kLockName};

/// summary.json text (nlohmann-json, keys of RunSummary; then `run_id` when not empty).
std::string SummaryJson(const RunSummary& summary, const std::string& run_id = "");

/// Streams timeseries.csv and robots.csv while the run goes, every `record_every` steps.
class RunRecorder : public RunObserver {
 public:
  /// Creates and locks the directory (OutputLockedError when another process writes it) and
  /// opens the temporary files. Throws OutputDirectoryError when the directory holds a study
  /// (nothing of the run written), std::runtime_error. Keeps a reference to `scene`, which
  /// must outlive the recorder (a temporary cannot bind).
  RunRecorder(const std::filesystem::path& dir, const Scene& scene, bool write_robots);
  RunRecorder(const std::filesystem::path& dir, Scene&& scene, bool write_robots) = delete;
  ~RunRecorder() override;
  /// Appends the step's rows. The first error (a full disk) is rethrown by every later OnStep
  /// and Finish, which write nothing more.
  void OnStep(const Simulation& sim) override;
  /// Writes summary.json and scene.resolved.yaml, syncs every file, then renames them all
  /// into place and writes manifest.json last. A failure (disk full) leaves no temporary and
  /// no file of this run under a final name. `commit_also`, when given, is called once this
  /// run's own files are renamed into place and before the manifest: it commits other outputs
  /// of the run (a video) and returns the files of this run that other writers committed into
  /// the directory (frames, the video), which the manifest lists too.
  void Finish(const RunSummary& summary,
              const std::function<std::vector<FileDigest>()>& commit_also = {});
  const std::string& run_id() const { return run_id_; }

 private:
  std::unique_ptr<AtomicFile> Open(const std::string& name);
  void WriteStep(const Simulation& sim);
  std::exception_ptr failure_;  // the first error of OnStep
  std::filesystem::path dir_;
  DirectoryLock lock_;
  std::string run_id_;
  const Scene& scene_;
  bool write_robots_;
  bool obstacles_ =
      false;  // the scene has obstacles: timeseries gets min_clearance_obstacles_controller
  std::unique_ptr<AtomicFile> timeseries_, robots_, outline_;
  long outline_every_ = 1;
  CsvBuffer row_;  // the rows of one step, reused (no allocation once grown)
};

/// A run's progress line (percent, simulated time, real-time factor, ETA) on a terminal,
/// erased when the run ends (OnEnd), before the verdict is printed; silent otherwise.
class RunProgress : public RunObserver {
 public:
  /// `out`, `assume_terminal`: see ProgressLine (tests draw into a file).
  RunProgress(const Scene& scene, bool enabled, std::FILE* out = stderr,
              bool assume_terminal = false, double min_interval_seconds = 0.2);
  void OnStep(const Simulation& sim) override;
  void OnEnd(const Simulation& sim) override;

 private:
  double duration_;  // s, copied: nothing refers to the scene
  ProgressLine line_;
};

/// The per-stage wall-time table of `regiontrack run --profile` (summary.stage_seconds).
std::string StageTable(const RunSummary& summary);

/// The human verdict printed at the end of a run.
std::string Verdict(const RunSummary& summary, const std::string& out_dir);

}  // namespace rt
