#pragma once
/// When a small run stops handing parts of its step to the second core for a while.
///
/// Below parallel_min_robots a Simulation with two threads gives its worker the step's
/// monitors and disturbances at the step's start (Simulation::StartMonitors). Whichever thread
/// claims a part first runs it, so the results never depend on this policy; only the wall
/// time does. Two things can go wrong on a machine with more runnable threads than cores:
///
/// - the worker is descheduled before it comes back from the last step's task: the step runs
///   its parts in place (no wait, no gain), while a spinning worker still takes CPU time the
///   main thread could have;
/// - the worker is descheduled in the middle of a part it claimed: the main thread waits for
///   it, up to a scheduler time slice (milliseconds, against a step of tens of microseconds).
///
/// Each window of kWindow steps is judged on what it measured: it was bad when the worker was
/// absent at more than half of its step starts, or when the main thread waited for it longer
/// than half the time the worker's parts took it (the waits cost more than half of what the
/// overlap saved). The worker's time is wall time: a worker descheduled inside a part counts
/// the lost slice as saved, which only makes the rule slower to pause when the main thread did
/// not wait for that part. After a bad window every part runs in place for a pause, then the
/// worker is tried for another window. The pause doubles with each bad window in a row, from
/// kFirstPause to kLongestPause steps, and starts again from kFirstPause after a good window: a
/// brief disturbance costs little, and a machine that stays loaded is probed for 1 window in
/// 129 (256 steps in 256 + 32,768).
///
/// An earlier rule counted a step as "late" when the worker was absent or was waited for, and
/// paused for 4,096 steps after 1 late step in 8 of a 256-step window. The worker is absent in
/// bursts of a few milliseconds (another process takes its core), so such windows came 0 to 5
/// times a 20 s paper2d run at load 1.3 and 5 times at load 5, each pausing for 4,096 steps
/// although the waits themselves were 8 ms at most per run.
#include <algorithm>

namespace rt {

class OverlapGovernor {
 public:
  static constexpr int kWindow = 256;           ///< steps judged together (6 ms at 49 robots)
  static constexpr long kFirstPause = 2048;     ///< steps in place after a bad window
  static constexpr long kLongestPause = 32768;  ///< the most, after bad windows in a row

  /// Called at the start of step `step` (once per step, in order): true when this step's parts
  /// run in place. A window is the kWindow steps that did not run in place; it is judged when
  /// it is full, at the start of the step after it.
  bool BeginStep(long step) {
    if (step < paused_until_) return true;
    if (steps_ == kWindow) {
      const bool absent_mostly = 2 * absent_ > steps_;
      const bool waits_cost = waited_seconds_ > 0.0 && 2.0 * waited_seconds_ > saved_seconds_;
      steps_ = absent_ = 0;
      waited_seconds_ = saved_seconds_ = 0.0;
      if (absent_mostly || waits_cost) {
        paused_until_ = step + pause_;
        pause_ = std::min(2 * pause_, kLongestPause);
        ++pauses_;
        return true;
      }
      pause_ = kFirstPause;
    }
    ++steps_;
    return false;
  }
  /// The worker had not come back from the last task at this step's start (its parts run in
  /// place this step).
  void Absent() { ++absent_; }
  /// The main thread waited `seconds` for a part the worker had claimed.
  void Waited(double seconds) { waited_seconds_ += seconds; }
  /// The worker ran a part that took it `seconds` of wall time (time the main thread did not
  /// spend: the monitors, the disturbances).
  void Saved(double seconds) { saved_seconds_ += seconds; }

  /// How many windows were bad so far (tests, diagnostics).
  long pauses() const { return pauses_; }

 private:
  int steps_ = 0, absent_ = 0;
  double waited_seconds_ = 0.0, saved_seconds_ = 0.0;
  long paused_until_ = 0;
  long pause_ = kFirstPause;  // the next pause
  long pauses_ = 0;
};

}  // namespace rt
