#pragma once
/// The running figures of a run's summary, kept step by step for a Simulation driven from
/// outside RunScene (the Python module): the same rules as RunScene in app/sim/simulation.cpp,
/// which tests/python/test_simulation.py checks by comparing both summaries on real scenes.
#include <optional>
#include <string>

#include "app/sim/simulation.h"

namespace rt {

class RunTally {
 public:
  explicit RunTally(const Scene& scene);
  /// After a step whose metrics are fresh (Simulation::step_metrics_fresh()).
  void Observe(const Simulation& sim);
  /// The summary of the run so far (not finished: completed false, failure_reason says so).
  RunSummary Partial(const Simulation& sim, double wall_seconds) const;
  /// The summary of the ended run; checks the final state's separation as RunScene does.
  RunSummary Final(Simulation& sim, double wall_seconds) const;

 private:
  RunSummary Summarise(const Simulation& sim, double wall_seconds, bool completed) const;

  const Scene& scene_;
  RunSummary running_;
  std::optional<double> last_not_inside_, last_not_inside_strict_;
  bool warned_adaptation_ = false;
  StepMetrics last_;
};

}  // namespace rt
