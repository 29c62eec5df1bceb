#pragma once
/// The draws of one run of a study: (study, run index) -> the scene overrides of the run and
/// the values recorded for it. Deterministic: a run's draws depend on the master seed and the
/// run index only, never on the order or the process in which runs execute, nor on the cell of
/// a sweep: draw k is the same in every cell (the cells are paired as the controllers are).
///
/// Random streams (core/random.h):
///   run seed      s_k = DeriveSeed(study.seed, k)   (also the run's scene `seed`)
///   parameter p   SplitMix64(DeriveSeed(s_k, FNV-1a 64 of p's key path))
/// so adding or removing a parameter leaves the draws of the others as they were. Entries of a
/// list or per-robot key are drawn in order from the parameter's stream.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/random.h"
#include "scenes/scene.h"
#include "scenes/study_loader.h"

namespace rt {

/// What one run draws.
struct RunDraw {
  int64_t run = 0;
  int64_t cell = 0;                            ///< the sweep's cell (0 without a sweep)
  uint64_t seed = 0;                           ///< the run seed, also the scene's `seed`
  std::vector<std::string> overrides;          ///< set, "seed=...", the cell's values, the samples
  std::vector<std::string> values;             ///< one text per sample column ("" when not drawn)
  std::vector<std::vector<double>> per_robot;  ///< per kPerRobot parameter, in study order
  std::optional<std::string> error;  ///< the sampled scene is invalid (a SceneError's text)
};

/// s_k = DeriveSeed(study.seed, run).
uint64_t RunSeed(const Study& study, int64_t run);

/// One number from a distribution (a choice returns one of its numbers).
double DrawNumber(const Distribution& d, SplitMix64& rng);
/// The index of a choice, by its weights.
size_t DrawChoice(const Distribution& d, SplitMix64& rng);

/// The draws of run `run` in cell `cell`. A per-robot parameter needs the robots of the run's
/// scene (their count, and their base values for scale_ draws): the scene is compiled once
/// without the per-robot overrides, and a SceneError there is returned in `error`, not thrown.
/// The random numbers drawn depend on (study.seed, run) only, never on the cell.
RunDraw DrawRun(const Study& study, int64_t run, int64_t cell = 0);

/// The run's scene for one controller, by its name in study.controllers (overrides, the
/// controller's own `set`, controller.type). Throws SceneError.
Scene CompileRunScene(const Study& study, const RunDraw& draw, const std::string& controller);

/// The sample columns of runs.csv, in order (the parameters' columns).
std::vector<std::string> SampleColumns(const Study& study);

/// The keys of the per-robot parameters, in study order.
std::vector<std::string> PerRobotKeys(const Study& study);

}  // namespace rt
