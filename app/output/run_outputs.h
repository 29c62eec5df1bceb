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
  RunRecorder(const std::filesystem::path& dir, const Scene& scene, bool write_robots);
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

/// Progress on a terminal (percent, simulated time, real-time factor, ETA); silent otherwise.
class ProgressLine : public RunObserver {
 public:
  explicit ProgressLine(const Scene& scene, bool enabled);
  ~ProgressLine() override;
  void OnStep(const Simulation& sim) override;

 private:
  const Scene& scene_;
  bool enabled_;
  double start_ = 0.0, last_ = 0.0;
};

/// The human verdict printed at the end of a run.
std::string Verdict(const RunSummary& summary, const std::string& out_dir);

}  // namespace rt
