#include "app/python/run_tally.h"

#include <algorithm>
#include <limits>
#include <sstream>

namespace rt {
namespace {

std::string Format(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

}  // namespace

RunTally::RunTally(const Scene& scene) : scene_(scene) {
  RunSummary& s = running_;
  s.scene = scene.name;
  s.controller = ControllerName(scene.controller.kind);
  s.dim = scene.dim;
  s.n_robots = scene.n_robots();
  s.duration = scene.duration;
  s.dt = scene.dt;
  s.seed = scene.seed;
  s.inside_tolerance = scene.inside_tolerance;
  s.safe_distance_r = std::numeric_limits<double>::infinity();
  for (const RobotGains& g : scene.controller.gains)
    s.safe_distance_r = std::min(s.safe_distance_r, g.r);
  s.min_sep_T = std::numeric_limits<double>::infinity();
  s.min_sep_T_controller = std::numeric_limits<double>::infinity();
  s.min_clearance_world = std::numeric_limits<double>::infinity();
  last_.max_row = 0.0;
}

void RunTally::Observe(const Simulation& sim) {
  RunSummary& s = running_;
  const StepMetrics& m = sim.metrics();
  last_ = m;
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
  s.collision_steps += m.penetrating_pairs > 0;
  s.max_adaptation_step_ratio = std::max(s.max_adaptation_step_ratio, m.adaptation_step_ratio);
  if (!warned_adaptation_ && m.adaptation_step_ratio > 2.0) {
    warned_adaptation_ = true;
    s.warnings.push_back("adaptation step ratio k_theta |Y|^2 dt^2 / M reached " +
                         Format(m.adaptation_step_ratio) + " at t = " + Format(m.time) +
                         " s (the discrete adaptive law is stable below about 4)");
  }
}

RunSummary RunTally::Partial(const Simulation& sim, double wall_seconds) const {
  RunSummary s = Summarise(sim, wall_seconds, false);
  if (!sim.stop_reason())
    s.failure_reason = "the run has not ended (step " + std::to_string(sim.step_index()) + " of " +
                       std::to_string(scene_.steps()) + ")";
  s.success = false;
  return s;
}

RunSummary RunTally::Final(Simulation& sim, double wall_seconds) const {
  bool completed = !sim.stop_reason() && sim.step_index() >= scene_.steps();
  // the separation of the final state, which no step checked
  if (completed) sim.CheckFinalSeparation();
  if (sim.stop_reason()) completed = false;
  RunSummary s = Summarise(sim, wall_seconds, completed);
  return s;
}

RunSummary RunTally::Summarise(const Simulation& sim, double wall_seconds, bool completed) const {
  RunSummary s = running_;
  s.steps = sim.step_index();
  s.wall_seconds = wall_seconds;
  s.realtime_factor = wall_seconds > 0.0 ? sim.time() / wall_seconds : 0.0;
  s.completed = completed;
  s.stage_seconds = sim.stage_seconds();
  const Simulation::Separation& final_sep = sim.separation();
  s.min_sep_T = std::min(s.min_sep_T, final_sep.min_sep_T);
  if (final_sep.min_clearance_world < s.min_clearance_world) {
    s.min_clearance_world = final_sep.min_clearance_world;
    s.min_clearance_exact = final_sep.clearance_exact;
  }
  s.final_max_violation = last_.max_violation;
  s.final_max_row = last_.max_row;
  s.final_n_inside = last_.n_inside;
  s.final_n_inside_strict = last_.n_inside_strict;
  s.final_max_s = last_.max_s;
  s.final_max_dzeta = last_.max_dzeta;
  if (completed && last_.n_inside == s.n_robots)
    s.time_all_inside = last_not_inside_ ? *last_not_inside_ + scene_.dt : 0.0;
  if (completed && last_.n_inside_strict == s.n_robots)
    s.time_all_inside_strict = last_not_inside_strict_ ? *last_not_inside_strict_ + scene_.dt : 0.0;

  // verdict, as RunScene's
  if (sim.stop_reason()) {
    s.failure_reason = "stopped: " + *sim.stop_reason();
  } else if (!s.time_all_inside) {
    s.failure_reason = std::to_string(s.n_robots - last_.n_inside) + " of " +
                       std::to_string(s.n_robots) +
                       " robots outside the region (beyond the inside tolerance) at the end";
  } else if (s.collision_steps > 0) {
    s.failure_reason =
        "robots physically collided in " + std::to_string(s.collision_steps) + " steps (FCL)";
  } else if (!(s.min_sep_T > s.safe_distance_r)) {
    s.failure_reason =
        "minimum T-space separation " + Format(s.min_sep_T) + " not above the safe distance r";
  }
  s.success = !s.failure_reason;
  return s;
}

}  // namespace rt
