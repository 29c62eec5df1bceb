#pragma once
/// The one tally of a run's summary: the running figures kept step by step and the verdict at
/// the end. RunScene uses it, and so does any caller that drives a Simulation itself (the
/// Python module's stepped `Simulation`), so both report the same summary bit for bit
/// (tests/python/test_module.py compares them on plain, obstacle and check_every > 1 scenes).
#include <optional>
#include <vector>

#include "app/sim/simulation.h"

namespace rt {

class RunTally {
 public:
  /// Copies what it needs of `scene` (keeps no reference to it).
  explicit RunTally(const Scene& scene);

  /// After every Simulation::Step, also one that stopped: the figures of a step whose metrics
  /// are fresh (Simulation::step_metrics_fresh()) and the controller's obstacle clearance.
  void OnStep(const Simulation& sim);

  /// The summary of the ended run (completed, or stopped): checks the final state's separation,
  /// which no step checked, and decides the verdict. `wall_seconds` is the run's wall time;
  /// `recording_seconds` the observers' (stage_seconds' "recording").
  RunSummary Finish(Simulation& sim, double wall_seconds, double recording_seconds) const;

  /// The summary of a run that has not ended: completed and success false, failure_reason
  /// says so (or gives the stop reason).
  RunSummary Partial(const Simulation& sim, double wall_seconds, double recording_seconds) const;

 private:
  /// The summary at this point, with `completed` and the verdict from it.
  RunSummary Summarise(const Simulation& sim, double wall_seconds, double recording_seconds,
                       bool completed) const;

  long total_steps_ = 0;
  double dt_ = 0.0;
  RunSummary running_;  // the figures kept over the steps
  std::optional<double> last_not_inside_, last_not_inside_strict_;
  bool warned_adaptation_ = false;
  StepMetrics last_;  // the last fresh step's metrics
  // actuator limits (robots.max_force)
  std::vector<long> saturated_run_;  // current saturation episode per robot, steps
  long saturated_robot_steps_ = 0, robot_steps_ = 0, longest_run_ = 0;
};

}  // namespace rt
