#pragma once
/// The run directory: timeseries.csv, robots.csv, region.csv (2D), summary.json,
/// scene.resolved.yaml.
///
/// Every file is written to a temporary name in the same directory and renamed into place
/// when complete, so a reader (or a killed run) never sees a half-written file under its
/// final name.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/common/progress_line.h"
#include "app/sim/simulation.h"

namespace rt {

/// Writes `text` to `path` atomically (temporary file in the same directory, fsync, rename).
/// Throws std::runtime_error naming the path on failure.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& text);

/// summary.json text (nlohmann-json, keys of RunSummary).
std::string SummaryJson(const RunSummary& summary);

/// Streams timeseries.csv and robots.csv while the run goes, every `record_every` steps.
class RunRecorder : public RunObserver {
 public:
  /// Creates the directory and opens the temporary files. Throws std::runtime_error.
  /// Keeps a reference to `scene`, which must outlive the recorder (a temporary cannot bind).
  RunRecorder(const std::filesystem::path& dir, const Scene& scene, bool write_robots);
  RunRecorder(const std::filesystem::path& dir, Scene&& scene, bool write_robots) = delete;
  ~RunRecorder() override;
  void OnStep(const Simulation& sim) override;
  /// Writes summary.json and scene.resolved.yaml, renames the CSV files into place.
  void Finish(const RunSummary& summary);

 private:
  struct File {
    std::FILE* handle = nullptr;
    std::filesystem::path temp, final;
  };
  void Open(File& f, const std::string& name);
  void Close(File& f, bool keep);
  std::filesystem::path dir_;
  const Scene& scene_;
  bool write_robots_;
  bool obstacles_ = false;  // the scene has obstacles: timeseries gets min_clearance_obstacles
  File timeseries_, robots_, outline_;
  long outline_every_ = 1;
  std::string buffer_;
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
