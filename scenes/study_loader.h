#pragma once
/// Study loader: a Monte-Carlo study YAML -> a validated, plain Study.
///
/// A study names a base scene, a run count, a master seed, the controllers to compare and the
/// scene keys to sample, each with a distribution. Parsing is as strict as the scene loader's
/// (unknown keys, wrong types and broken rules are errors) and errors are the same
/// rt::SceneError, "file:line:column: key.path: rule". The schema is documented in
/// docs/reference/studies.md; the draws of one run are made by scenes/study_sampler.h.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace rt {

enum class DistributionKind { kUniform, kNormal, kLogNormal, kTruncatedNormal, kChoice };

/// A distribution of one sampled value.
struct Distribution {
  DistributionKind kind = DistributionKind::kUniform;
  double lo = 0.0, hi = 0.0;         ///< uniform [lo, hi); truncated normal bounds (may be +-inf)
  double mean = 0.0, std = 0.0;      ///< normal and truncated normal
  double mu = 0.0, sigma = 0.0;      ///< log-normal: ln x ~ N(mu, sigma^2)
  std::vector<std::string> choices;  ///< choice: each value as one-line YAML text
  std::vector<double> numbers;       ///< choice: the values as numbers, when all are numbers
  std::vector<double> weights;       ///< choice: one per value, normalised to sum 1
};

/// What kind of value a sampled key holds in the base scene.
enum class ParameterShape {
  kScalar,    ///< one number (or any YAML value for a choice)
  kList,      ///< a list of numbers (frequencies_hz, a vector); numeric draws per entry
  kPerRobot,  ///< robots.mass, robots.damping: one value per robot, passed as a list override
};

/// One sampled scene key.
struct StudyParameter {
  std::string key;  ///< scene key path ("disturbance.bound", "robots.mass")
  Distribution distribution;
  bool relative = false;  ///< scale_*: the draw multiplies the base scene's value
  bool per_entry = true;  ///< lists and per-robot keys: one draw per entry (false: one for all)
  ParameterShape shape = ParameterShape::kScalar;
  std::vector<double> base;          ///< kScalar / kList and relative: the base scene's value(s)
  uint64_t stream = 0;               ///< random stream of the key: FNV-1a 64 of `key`
  std::vector<std::string> columns;  ///< its runs.csv columns
};

/// One axis of a study's full-factorial `sweep`: a scene key and the values it takes.
struct SweepAxis {
  std::string key;                  ///< scene key path ("robots.max_force")
  std::vector<std::string> values;  ///< each value as one-line YAML text; "null": key absent
};

/// One entry of a study's `controllers`: a controller type, possibly with its own overrides
/// (`{name: proposed-aw, controller: proposed, set: {controller.saturation: ...}}`).
struct ControllerVariant {
  std::string name;              ///< its label in runs.csv, summary.json and the journal
  std::string type;              ///< controller.type: proposed | conventional
  std::vector<std::string> set;  ///< its overrides "key=value", applied after the cell's
};

/// How many of a sweep's cells the loader compiles (a swept value that the scene refuses is an
/// error at load, file:line:column, rather than a failed row of every run).
enum class CellCheck {
  kEveryCell,  ///< every cell with every controller: what a study checks before it runs
  /// each swept value once (the other keys at their first value) with every controller, at
  /// most PlanSceneLimit scenes: a dry run's plan; combinations of values are not compiled
  kEachValue,
};

/// The scenes a CellCheck::kEachValue load compiles at most, and the robots of all of them
/// (so a plan takes seconds, whatever the scene's size).
constexpr int64_t kMaxPlanScenes = 1000;
constexpr int64_t kMaxPlanRobots = 200'000;
/// The scenes a plan compiles at most for a base scene of `robots` robots: kMaxPlanScenes, fewer
/// for a large scene (20 for 10,000 robots), never less than one per controller.
int64_t PlanSceneLimit(int64_t robots, int64_t controllers);

/// How LoadStudyFile / LoadStudyString check a study.
struct StudyLoadOptions {
  CellCheck cells = CellCheck::kEveryCell;
  /// Called after each cell scene compiled: (compiled, to compile). May be empty.
  std::function<void(int64_t, int64_t)> progress;
};

/// A file that a study's scenes read, with a digest of its bytes when the study was loaded.
struct StudyInput {
  std::string path;    ///< as the scene loader opened it
  std::string digest;  ///< 16 hex digits of FNV-1a 64 over the file's bytes
};

/// A validated study: everything a run needs, as plain data.
struct Study {
  std::string source;       ///< the study file (or the source name of a string)
  std::string name;         ///< `name`, default the file's stem
  std::string base_yaml;    ///< the base scene's YAML text
  std::string base_source;  ///< where the base scene came from (its file, or the study file)
  int base_robots = 0;      ///< robots of the base scene (with `set` applied)
  int64_t runs = 0;
  uint64_t seed = 1;                        ///< master seed
  std::vector<std::string> controllers;     ///< the controllers' names, in comparison order
  std::vector<ControllerVariant> variants;  ///< one per `controllers` entry, same order
  std::vector<std::string> set;             ///< fixed overrides "key=value", applied first
  std::vector<StudyParameter> parameters;
  /// The full-factorial sweep, axes in file order; cells are numbered with the last axis
  /// fastest (nested loops in file order). No sweep: one cell, without overrides.
  std::vector<SweepAxis> sweep;
  /// Every file read by the scenes compiled at load (the base scene with each controller and,
  /// with CellCheck::kEveryCell, every cell), in the order first read: the base scene file
  /// (when `base` names one) and the mesh files.
  std::vector<StudyInput> inputs;
  /// What the load compiled of the sweep: the cells (each with every controller), the swept
  /// values among them, and whether that was every cell.
  int64_t cells_checked = 0;
  int64_t values_checked = 0;
  bool every_cell_checked = true;
  /// 16 hex digits of FNV-1a 64 over everything that decides a run's result (base scene text,
  /// set, seed, controllers, parameters, sweep, the bytes of every mesh in `inputs`; not `runs`,
  /// `name` or where the files are): resume refuses a mismatch.
  std::string fingerprint;
};

/// "" when `runs` runs of `study` fit (runs x controllers x cells in int64 and the kept results
/// in this machine's physical memory), else the rule, naming the estimate: for `--runs` too.
std::string StudySizeProblem(const Study& study, int64_t runs);
/// The number of cells of the sweep (1 without one).
int64_t CellCount(const Study& study);
/// The value text of every axis in cell `cell` ("null": the key absent).
std::vector<std::string> CellValues(const Study& study, int64_t cell);
/// The scene overrides "key=value" of cell `cell` (none for a null value).
std::vector<std::string> CellOverrides(const Study& study, int64_t cell);
/// The variant named `name`; nullptr when the study has none.
const ControllerVariant* FindVariant(const Study& study, const std::string& name);

/// Scene keys that hold one value per robot.
bool IsPerRobotKey(const std::string& key);

/// Loads a study file; a relative `base` path is relative to the file's directory.
/// Throws SceneError (scenes/scene_loader.h).
Study LoadStudyFile(const std::string& path, const StudyLoadOptions& options = {});

/// Loads a study from YAML text; `source_name` stands in for the file in errors and
/// `base_dir` resolves a relative `base` path. Throws SceneError.
Study LoadStudyString(const std::string& yaml_text, const std::string& source_name,
                      const std::string& base_dir = ".", const StudyLoadOptions& options = {});

}  // namespace rt
