#include "app/output/run_outputs.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <exception>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "app/output/csv_text.h"
#include "core/region_metrics.h"

namespace rt {
namespace {

namespace fs = std::filesystem;

/// JSON number, or null for a non-finite value (JSON has no infinity).
nlohmann::json Number(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

}  // namespace

std::string SummaryJson(const RunSummary& s, const std::string& run_id) {
  nlohmann::ordered_json j;
  j["scene"] = s.scene;
  j["controller"] = s.controller;
  j["dim"] = s.dim;
  j["n_robots"] = s.n_robots;
  j["duration"] = s.duration;
  j["dt"] = s.dt;
  j["steps"] = s.steps;
  j["seed"] = s.seed;
  j["wall_seconds"] = s.wall_seconds;
  j["realtime_factor"] = s.realtime_factor;
  j["peak_tau_norm"] = s.peak_tau_norm;
  j["peak_tau_time"] = s.peak_tau_time;
  j["time_all_inside"] = s.time_all_inside ? nlohmann::json(*s.time_all_inside) : nullptr;
  j["time_all_inside_strict"] =
      s.time_all_inside_strict ? nlohmann::json(*s.time_all_inside_strict) : nullptr;
  j["inside_tolerance"] = s.inside_tolerance;
  j["final_max_violation"] = s.final_max_violation;
  j["final_max_row"] = s.final_max_row;
  j["final_n_inside"] = s.final_n_inside;
  j["final_n_inside_strict"] = s.final_n_inside_strict;
  j["min_sep_T"] = Number(s.min_sep_T);
  j["min_sep_T_controller"] = Number(s.min_sep_T_controller);
  j["safe_distance_r"] = s.safe_distance_r;
  j["min_clearance_world"] = Number(s.min_clearance_world);
  j["min_clearance_exact"] = s.min_clearance_exact;
  j["collision_steps"] = s.collision_steps;
  j["final_max_s"] = s.final_max_s;
  j["final_max_dzeta"] = s.final_max_dzeta;
  j["max_adaptation_step_ratio"] = s.max_adaptation_step_ratio;
  j["peak_tau_applied"] = s.peak_tau_applied;
  j["saturated_fraction"] = s.saturated_fraction;
  j["longest_saturation_s"] = s.longest_saturation_s;
  j["peak_tau_jump"] = s.peak_tau_jump;
  j["tau_jump_steps"] = s.tau_jump_steps;
  if (s.has_obstacles) {
    j["min_clearance_obstacles"] = Number(s.min_clearance_obstacles);  // FCL, independent
    j["min_clearance_obstacles_controller"] = Number(s.min_clearance_obstacles_controller);
    j["obstacle_safe_clearance_r"] = s.obstacle_safe_clearance;
    j["obstacle_collision_steps"] = s.obstacle_collision_steps;
  }
  j["completed"] = s.completed;
  j["success"] = s.success;
  j["failure_reason"] = s.failure_reason ? nlohmann::json(*s.failure_reason) : nullptr;
  j["warnings"] = s.warnings;
  nlohmann::ordered_json stages = nlohmann::ordered_json::object();
  for (int k = 0; k < kStageCount; ++k)
    stages[StageName(static_cast<Stage>(k))] = s.stage_seconds[static_cast<size_t>(k)];
  j["stage_seconds"] = stages;  // wall time: differs between runs, like wall_seconds
  if (!run_id.empty()) j["run_id"] = run_id;
  return j.dump(2) + "\n";
}

RunRecorder::RunRecorder(const fs::path& dir, const Scene& scene, bool write_robots)
    : dir_(dir), lock_(dir), run_id_(NewRunId()), scene_(scene), write_robots_(write_robots) {
  RefuseStudyDirectory(dir_, "--out");  // again under the lock: a study cannot start meanwhile
  timeseries_ = Open(run_files::kTimeseries);
  timeseries_->Write(
      "t,max_tau,mean_tau,max_violation,max_row,n_inside,n_inside_strict,min_sep_T,"
      "min_clearance_world,max_s,max_dzeta,max_tau_applied,n_saturated");
  obstacles_ = !scene.controller.obstacles.empty();
  timeseries_->Write(obstacles_ ? ",min_clearance_obstacles,min_clearance_obstacles_controller\n"
                                : "\n");
  if (scene.dim == 2) {
    // the region's boundary at seven instants, for plots (tools/plot_run.py)
    outline_ = Open(run_files::kRegion);
    outline_->Write("t,row,x,y\n");
    outline_every_ = std::max(1L, scene.steps() / 6);
  }
  if (write_robots_) {
    robots_ = Open(run_files::kRobots);
    const bool d3 = scene.dim == 3;
    robots_->Write(d3 ? "t,id,x,y,z,vx,vy,vz,tau_x,tau_y,tau_z,tau_applied_x,tau_applied_y,"
                        "tau_applied_z,"
                      : "t,id,x,y,vx,vy,tau_x,tau_y,tau_applied_x,tau_applied_y,");
    robots_->Write("s_norm,violation,beta_hat,theta_hat_M,theta_hat_eta\n");
  }
}

// an unfinished recorder (exception) leaves no file under a final name: the AtomicFiles
// remove their temporaries
RunRecorder::~RunRecorder() = default;

std::unique_ptr<AtomicFile> RunRecorder::Open(const std::string& name) {
  return std::make_unique<AtomicFile>(dir_ / name);
}

void RunRecorder::OnStep(const Simulation& sim) {
  if (failure_) std::rethrow_exception(failure_);
  try {
    WriteStep(sim);
  } catch (...) {
    failure_ = std::current_exception();
    throw;
  }
}

void RunRecorder::WriteStep(const Simulation& sim) {
  // every number is its shortest round-trip text (deterministic and exact), appended with
  // std::to_chars to a reused buffer (app/output/csv_text.h): no formatting library per number
  const StepMetrics& m = sim.metrics();
  const long k = static_cast<long>(std::llround(m.time / scene_.dt));
  if (outline_ && (k % outline_every_ == 0 || k + 1 == scene_.steps())) {
    const Region& region = scene_.controller.region;
    row_.clear();
    for (size_t row = 0; row < region.rows.size(); ++row)
      for (const Vec3& p : RowOutline2d(region.rows[row], sim.controller().frame, 121)) {
        row_.Append(m.time);
        row_.Append(',');
        row_.Append(row);
        row_.Append(',');
        row_.Append(p.x());
        row_.Append(',');
        row_.Append(p.y());
        row_.Append('\n');
      }
    outline_->Write(row_.view());
  }
  if (k % scene_.output.record_every != 0) return;
  row_.clear();
  for (const double value : {m.time, m.max_tau, m.mean_tau, m.max_violation, m.max_row}) {
    row_.Append(value);
    row_.Append(',');
  }
  row_.Append(m.n_inside);
  row_.Append(',');
  row_.Append(m.n_inside_strict);
  for (const double value :
       {m.min_sep_T, m.min_clearance_world, m.max_s, m.max_dzeta, m.max_tau_applied}) {
    row_.Append(',');
    row_.Append(value);
  }
  row_.Append(',');
  row_.Append(m.n_saturated);
  if (obstacles_) {  // inf: none within reach
    row_.Append(',');
    row_.Append(m.min_clearance_obstacles);
    row_.Append(',');
    row_.Append(m.min_clearance_obstacles_controller);
  }
  row_.Append('\n');
  timeseries_->Write(row_.view());
  if (!write_robots_) return;
  const ControllerData& c = sim.controller();
  const auto& x = sim.positions();
  const auto& v = sim.velocities();
  const auto& tau = sim.applied_input();
  const auto& tau_applied = sim.saturated_input();
  const int dim = scene_.dim;
  row_.clear();
  for (int i = 0; i < scene_.n_robots(); ++i) {
    row_.Append(m.time);
    row_.Append(',');
    row_.Append(i);
    for (const auto* vectors : {&x, &v, &tau, &tau_applied})
      for (int k2 = 0; k2 < dim; ++k2) {
        row_.Append(',');
        row_.Append((*vectors)[i][k2]);
      }
    for (const double value : {c.s[i].norm(), sim.robot_violation()[i], c.beta_hat[i],
                               c.theta_hat[i][0], c.theta_hat[i][1]}) {
      row_.Append(',');
      row_.Append(value);
    }
    row_.Append('\n');
  }
  robots_->Write(row_.view());
}

void RunRecorder::Finish(const RunSummary& summary,
                         const std::function<std::vector<FileDigest>()>& commit_also) {
  if (failure_) std::rethrow_exception(failure_);
  std::unique_ptr<AtomicFile> resolved = Open(run_files::kResolvedScene);
  resolved->Write(scene_.resolved_yaml);
  std::unique_ptr<AtomicFile> summary_file = Open(run_files::kSummary);
  summary_file->Write(SummaryJson(summary, run_id_));
  std::vector<AtomicFile*> files;
  for (AtomicFile* f :
       {timeseries_.get(), robots_.get(), outline_.get(), resolved.get(), summary_file.get()})
    if (f) files.push_back(f);
  // every byte on disk first (a full disk fails here, before any rename), then the renames
  for (AtomicFile* f : files) f->Sync();
  std::vector<FileDigest> digests;
  for (AtomicFile* f : files) digests.push_back(f->Commit());
  if (commit_also) {
    const std::vector<FileDigest> also = commit_also();
    digests.insert(digests.end(), also.begin(), also.end());
  }
  WriteManifest(dir_, run_id_, digests);
}

RunProgress::RunProgress(const Scene& scene, bool enabled, std::FILE* out, bool assume_terminal,
                         double min_interval_seconds)
    : duration_(scene.duration), line_(enabled, min_interval_seconds, out, assume_terminal) {}

void RunProgress::OnStep(const Simulation& sim) {
  if (!line_.Due()) return;
  const double t = sim.time();
  const double fraction = duration_ > 0.0 ? t / duration_ : 1.0;
  const double wall = line_.elapsed_seconds();
  const double rtf = wall > 0.0 ? t / wall : 0.0;
  const double eta = fraction > 0.0 ? wall * (1.0 - fraction) / fraction : 0.0;
  line_.Show(fmt::format("{:5.1f}%  t = {:.2f} / {:.2f} s  {:.1f}x real time  ETA {:.1f} s",
                         100.0 * fraction, t, duration_, rtf, eta));
}

void RunProgress::OnEnd(const Simulation&) { line_.Clear(); }

std::string StageTable(const RunSummary& s) {
  double total = 0.0;
  for (double seconds : s.stage_seconds) total += seconds;
  const double steps = s.steps > 0 ? static_cast<double>(s.steps) : 1.0;
  std::string text =
      fmt::format("  {:<14} {:>10} {:>12} {:>7}\n", "stage", "seconds", "us per step", "share");
  for (int k = 0; k < kStageCount; ++k) {
    const double seconds = s.stage_seconds[static_cast<size_t>(k)];
    text +=
        fmt::format("  {:<14} {:>10.4f} {:>12.3f} {:>6.1f}%\n", StageName(static_cast<Stage>(k)),
                    seconds, 1e6 * seconds / steps, total > 0.0 ? 100.0 * seconds / total : 0.0);
  }
  text +=
      fmt::format("  {:<14} {:>10.4f} {:>12.3f}   (wall {:.4f} s; monitors may overlap physics)\n",
                  "sum", total, 1e6 * total / steps, s.wall_seconds);
  return text;
}

std::string Verdict(const RunSummary& s, const std::string& out_dir) {
  std::string text = fmt::format("{} ({}, {} robots, {}D): {}\n", s.scene, s.controller, s.n_robots,
                                 s.dim, s.success ? "success" : "FAILURE");
  if (s.failure_reason) text += fmt::format("  reason: {}\n", *s.failure_reason);
  if (s.time_all_inside)
    text += fmt::format("  all robots inside from t = {:.3f} s (tolerance {} m)\n",
                        *s.time_all_inside, s.inside_tolerance);
  else
    text += fmt::format("  robots inside at the end: {} of {} (tolerance {} m)\n", s.final_n_inside,
                        s.n_robots, s.inside_tolerance);
  text += fmt::format("  strictly inside (every f <= 0) at the end: {} of {}, max f = {:.4g}\n",
                      s.final_n_inside_strict, s.n_robots, s.final_max_row);
  text +=
      fmt::format("  peak |tau| = {:.4g} N at t = {:.3f} s\n", s.peak_tau_norm, s.peak_tau_time);
  if (s.actuator_limited)  // saturation is never silent
    text += fmt::format(
        "  actuator limit: peak applied |tau| = {:.4g} N, saturated {:.2f}% of robot-steps, "
        "longest episode {:.3f} s\n",
        s.peak_tau_applied, 100.0 * s.saturated_fraction, s.longest_saturation_s);
  text += fmt::format(
      "  min separation: T space {:.4g} (r = {:.4g}), world clearance {}{:.4g} m "
      "(FCL); collision steps: {}\n",
      s.min_sep_T, s.safe_distance_r, s.min_clearance_exact ? "" : ">= ", s.min_clearance_world,
      s.collision_steps);
  if (s.has_obstacles)
    text += fmt::format(
        "  min obstacle clearance {:.4g} m (FCL narrowphase; r = {:.4g} m); contact steps: {}\n",
        s.min_clearance_obstacles, s.obstacle_safe_clearance, s.obstacle_collision_steps);
  if (s.has_obstacles)
    text += fmt::format("  min obstacle clearance {:.4g} m (controller, analytic)\n",
                        s.min_clearance_obstacles_controller);
  text += fmt::format("  final max |s| = {:.3g} m/s, max |dzeta| = {:.3g}\n", s.final_max_s,
                      s.final_max_dzeta);
  text += fmt::format("  {} steps in {:.3f} s wall ({:.1f}x real time)\n", s.steps, s.wall_seconds,
                      s.realtime_factor);
  for (const std::string& w : s.warnings) text += "  warning: " + w + "\n";
  if (!out_dir.empty()) text += "  outputs: " + out_dir + "/\n";
  return text;
}

}  // namespace rt
