#include "app/sim/run_tally.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "app/sim/figures.h"

namespace rt {
namespace {

using sim_detail::MinSafeDistance;
std::string Format(double value) { return sim_detail::FormatFigure(value); }

/// "N of M robots outside ...", "robots physically collided ...": why a run that ended did not
/// succeed, or nothing.
std::optional<std::string> FailureReason(const RunSummary& s, const Simulation& sim,
                                         const StepMetrics& last) {
  if (sim.stop_reason()) return "stopped: " + *sim.stop_reason();
  if (!s.time_all_inside)
    return std::to_string(s.n_robots - last.n_inside) + " of " + std::to_string(s.n_robots) +
           " robots outside the region (beyond the inside tolerance) at the end";
  if (s.collision_steps > 0)
    return "robots physically collided in " + std::to_string(s.collision_steps) + " steps (FCL)";
  if (s.obstacle_collision_steps > 0)
    return "robots touched obstacles in " + std::to_string(s.obstacle_collision_steps) +
           " steps (FCL)";
  if (!(s.min_sep_T > s.safe_distance_r))
    return "minimum T-space separation " + Format(s.min_sep_T) + " not above the safe distance r";
  return std::nullopt;
}

}  // namespace

RunTally::RunTally(const Scene& scene) : total_steps_(scene.steps()), dt_(scene.dt) {
  RunSummary& s = running_;
  s.scene = scene.name;
  s.controller = ControllerName(scene.controller.kind);
  s.dim = scene.dim;
  s.n_robots = scene.n_robots();
  s.duration = scene.duration;
  s.dt = scene.dt;
  s.seed = scene.seed;
  s.inside_tolerance = scene.inside_tolerance;
  s.safe_distance_r = MinSafeDistance(scene);
  s.min_sep_T = std::numeric_limits<double>::infinity();
  s.min_sep_T_controller = std::numeric_limits<double>::infinity();
  s.min_clearance_world = std::numeric_limits<double>::infinity();
  s.has_obstacles = !scene.controller.obstacles.empty();
  s.obstacle_safe_clearance = scene.controller.obstacles.gains.r;
  for (const RobotGains& g : scene.controller.gains)
    s.actuator_limited = s.actuator_limited || std::isfinite(g.max_force);
  last_.max_row = 0.0;
  saturated_run_.assign(scene.n_robots(), 0);
}

void RunTally::OnStep(const Simulation& sim) {
  RunSummary& s = running_;
  // the controller's obstacle clearance of the step, also of a step that stopped on it
  if (s.has_obstacles && sim.controller().obstacles.clearance.size() > 0)
    s.min_clearance_obstacles_controller =
        std::min(s.min_clearance_obstacles_controller, sim.controller().obstacles.min_clearance);
  if (!sim.step_metrics_fresh()) return;
  const StepMetrics& m = sim.metrics();
  last_ = m;
  s.peak_tau_applied = std::max(s.peak_tau_applied, m.max_tau_applied);
  s.peak_tau_jump = std::max(s.peak_tau_jump, m.max_tau_jump);
  s.tau_jump_steps += m.max_tau_jump > kTauJumpThreshold;
  saturated_robot_steps_ += m.n_saturated;
  robot_steps_ += s.n_robots;
  if (s.actuator_limited)
    for (int i = 0; i < s.n_robots; ++i) {
      saturated_run_[i] = sim.saturated()[i] ? saturated_run_[i] + 1 : 0;
      longest_run_ = std::max(longest_run_, saturated_run_[i]);
    }
  if (m.max_tau > s.peak_tau_norm) {
    s.peak_tau_norm = m.max_tau;
    s.peak_tau_time = m.time;
  }
  if (m.n_inside < s.n_robots) last_not_inside_ = m.time;
  if (m.n_inside_strict < s.n_robots) last_not_inside_strict_ = m.time;
  s.min_sep_T = std::min(s.min_sep_T, m.min_sep_T);
  s.min_sep_T_controller = std::min(s.min_sep_T_controller, sim.controller().min_sep_T);
  if (m.min_clearance_world < s.min_clearance_world) {
    s.min_clearance_world = m.min_clearance_world;
    s.min_clearance_exact = m.clearance_exact;
  }
  // once per checked step: with monitor.check_every = k the monitors' figures are held over
  // the k - 1 unchecked steps and would otherwise count k times
  s.collision_steps += m.separation_checked && m.penetrating_pairs > 0;
  s.min_clearance_obstacles = std::min(s.min_clearance_obstacles, m.min_clearance_obstacles);
  s.obstacle_collision_steps += m.separation_checked && m.obstacle_contact_pairs > 0;
  s.max_adaptation_step_ratio = std::max(s.max_adaptation_step_ratio, m.adaptation_step_ratio);
  if (!warned_adaptation_ && m.adaptation_step_ratio > 2.0) {
    warned_adaptation_ = true;
    s.warnings.push_back("adaptation step ratio k_theta |Y|^2 dt^2 / M reached " +
                         Format(m.adaptation_step_ratio) + " at t = " + Format(m.time) +
                         " s (the discrete adaptive law is stable below about 4)");
  }
}

RunSummary RunTally::Finish(Simulation& sim, double wall_seconds, double recording_seconds) const {
  bool completed = !sim.stop_reason() && sim.step_index() >= total_steps_;
  // the separation of the final state, which no step checked
  if (completed) sim.CheckFinalSeparation();
  if (sim.stop_reason()) completed = false;
  return Summarise(sim, wall_seconds, recording_seconds, completed);
}

RunSummary RunTally::Partial(const Simulation& sim, double wall_seconds,
                             double recording_seconds) const {
  RunSummary s = Summarise(sim, wall_seconds, recording_seconds, false);
  if (!sim.stop_reason())
    s.failure_reason = "the run has not ended (step " + std::to_string(sim.step_index()) + " of " +
                       std::to_string(total_steps_) + ")";
  s.success = false;
  return s;
}

RunSummary RunTally::Summarise(const Simulation& sim, double wall_seconds, double recording_seconds,
                               bool completed) const {
  RunSummary s = running_;
  s.saturated_fraction =
      robot_steps_ > 0 ? static_cast<double>(saturated_robot_steps_) / robot_steps_ : 0.0;
  s.longest_saturation_s = static_cast<double>(longest_run_) * dt_;
  s.steps = sim.step_index();
  s.stage_seconds = sim.stage_seconds();
  s.stage_seconds[static_cast<int>(Stage::kRecording)] = recording_seconds;
  s.wall_seconds = wall_seconds;
  s.realtime_factor = wall_seconds > 0.0 ? sim.time() / wall_seconds : 0.0;
  s.completed = completed;
  // the final state's separation (measured by Finish; the last step's otherwise)
  const Simulation::Separation& final_sep = sim.separation();
  s.min_sep_T = std::min(s.min_sep_T, final_sep.min_sep_T);
  if (final_sep.min_clearance_world < s.min_clearance_world) {
    s.min_clearance_world = final_sep.min_clearance_world;
    s.min_clearance_exact = final_sep.clearance_exact;
  }
  s.min_clearance_obstacles =
      std::min(s.min_clearance_obstacles, final_sep.min_clearance_obstacles);
  s.obstacle_collision_steps += final_sep.obstacle_contact_pairs > 0;
  s.final_max_violation = last_.max_violation;
  s.final_max_row = last_.max_row;
  s.final_n_inside = last_.n_inside;
  s.final_n_inside_strict = last_.n_inside_strict;
  s.final_max_s = last_.max_s;
  s.final_max_dzeta = last_.max_dzeta;
  if (completed && last_.n_inside == s.n_robots)
    s.time_all_inside = last_not_inside_ ? *last_not_inside_ + dt_ : 0.0;
  if (completed && last_.n_inside_strict == s.n_robots)
    s.time_all_inside_strict = last_not_inside_strict_ ? *last_not_inside_strict_ + dt_ : 0.0;
  s.failure_reason = FailureReason(s, sim, last_);
  s.success = !s.failure_reason;
  return s;
}

}  // namespace rt
