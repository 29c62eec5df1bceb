#pragma once
/// `regiontrack batch STUDY.yaml`: a Monte-Carlo study, paired over the controllers, on a
/// thread pool and optionally over the ranks of an MPI job, journaled so that it resumes.
///
/// Output directory (every file but the journal is written atomically at the end, from the
/// journal's records, so an interrupted and resumed study ends with the same files):
///   journal.jsonl       header + one line per finished (cell, run, controller), fsynced
///   runs.csv            one row per (cell,) run and controller, sorted; samples and metrics
///                       (no wall-clock fields: reproducible bit for bit)
///   robot_samples.csv   per-robot sampled values (robots.mass, ...), one row per run and robot
///   summary.json        per controller (per cell of a sweep): success rate and metric
///                       statistics; paired differences of peak input with a 95% CI
///   timing.csv          wall-clock seconds of every simulation (not reproducible)
#include <cstdint>
#include <exception>
#include <optional>
#include <string>

namespace rt {

struct BatchOptions {
  std::string study_path;
  std::optional<int64_t> runs;  ///< overrides the study's run count
  int jobs = 0;                 ///< threads per process; 0: the cores (shared by local ranks)
  std::string out_dir;          ///< default runs/study-<name>
  bool resume = false;
  bool quiet = false;
  bool dry_run = false;  ///< load and check the study, print its cells and counts, run nothing
};

/// Runs the study and returns the exit status: 0 done (failed runs are results, not errors),
/// 1 I/O or internal error (out of memory included: never an abort), 2 bad input (study file
/// or options; nothing written).
int RunBatchCommand(const BatchOptions& options);

/// An exception's message for the user; an allocation failure (std::bad_alloc,
/// std::length_error) says so in words.
std::string ExceptionText(const std::exception& e);

}  // namespace rt
