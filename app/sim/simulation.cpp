#include "app/sim/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "core/random.h"
#include "core/region_metrics.h"

namespace rt {
namespace {

std::string Format(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

double MaxRadius(const Scene& scene) {
  double r = 0.0;
  for (const RobotSpec& robot : scene.robots) r = std::max(r, robot.radius);
  return r;
}

double MaxSensingRadius(const Scene& scene) {
  double R = 0.0;
  for (const RobotGains& g : scene.controller.gains) R = std::max(R, g.R);
  return R;
}

double MinSafeDistance(const Scene& scene) {
  double r = std::numeric_limits<double>::infinity();
  for (const RobotGains& g : scene.controller.gains) r = std::min(r, g.r);
  return r;
}

/// The first non-finite figure of a step's metrics or the controller's adaptive state, if any.
std::optional<std::string> NonFiniteValue(const StepMetrics& m, const ControllerData& c,
                                          const std::vector<double>& violation) {
  const std::pair<const char*, double> metrics[] = {
      {"max_tau", m.max_tau},
      {"mean_tau", m.mean_tau},
      {"max_violation", m.max_violation},
      {"max_row", m.max_row},
      {"max_s", m.max_s},
      {"max_dzeta", m.max_dzeta},
      {"adaptation_step_ratio", m.adaptation_step_ratio}};
  for (const auto& [name, value] : metrics)
    if (!std::isfinite(value)) return std::string("metric ") + name + " (" + Format(value) + ")";
  for (size_t i = 0; i < violation.size(); ++i) {
    if (!std::isfinite(violation[i]) || !std::isfinite(c.max_row[i]))
      return "region distance of robot " + std::to_string(i);
    if (!std::isfinite(c.beta_hat[i]) || !c.theta_hat[i].allFinite())
      return "adaptive estimate of robot " + std::to_string(i);
    if (!c.s[i].allFinite() || !c.dzeta[i].allFinite())
      return "sliding variable of robot " + std::to_string(i);
  }
  return std::nullopt;
}

}  // namespace

const char* StageName(Stage stage) {
  switch (stage) {
    case Stage::kController:
      return "controller";
    case Stage::kAdaptiveLaws:
      return "adaptive_laws";
    case Stage::kForces:
      return "forces";
    case Stage::kPhysics:
      return "physics";
    case Stage::kMonitors:
      return "monitors";
    case Stage::kMetrics:
      return "metrics";
    case Stage::kRecording:
      return "recording";
    case Stage::kCount:
      break;
  }
  return "?";
}

namespace {

using Clock = std::chrono::steady_clock;

/// Adds the wall time from its construction (or the last Lap) to a stage.
class StageClock {
 public:
  explicit StageClock(StageSeconds& seconds) : seconds_(seconds), last_(Clock::now()) {}
  void Lap(Stage stage) {
    const Clock::time_point now = Clock::now();
    seconds_[static_cast<int>(stage)] += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  StageSeconds& seconds_;
  Clock::time_point last_;
};

}  // namespace

Simulation::Simulation(Scene scene_in, const SimulationOptions& sim_options)
    : scene_(std::move(scene_in)), safe_distance_r_(MinSafeDistance(scene_)) {
  // mesh obstacles: the controller's nearest triangle from FCL's BVH instead of core's loop
  // (same distance, gradient and Hessian; core/triangle_mesh.h)
  InjectFclMeshDistance(scene_.controller.obstacles.obstacles);
  const Scene& scene = scene_;
  const int n = scene.n_robots();
  const int threads = sim_options.threads > 0
                          ? sim_options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const bool split_loops = threads > 1 && n >= sim_options.parallel_min_robots;
  if (split_loops || (threads > 1 && n >= sim_options.overlap_monitors_min_robots))
    pool_ = std::make_unique<ThreadPool>(split_loops ? threads : 2);
  if (split_loops) parallel_ = pool_->AsParallelFor();
  std::vector<PhysicsRobot> bodies(n);
  std::vector<double> radii(n);
  for (int i = 0; i < n; ++i) {
    const RobotSpec& r = scene.robots[i];
    bodies[i] = PhysicsRobot{r.position, r.velocity, r.radius, r.mass};
    radii[i] = r.radius;
  }
  BulletWorldOptions options;
  options.dim = scene.dim;
  options.dt = scene.dt;
  options.gravity = scene.physics.gravity;
  options.contacts = scene.physics.contacts;
  // the obstacles are Bullet bodies too (static or kinematic), so contact with them is physical
  world_ = std::make_unique<BulletWorld>(options, bodies, scene.controller.obstacles.obstacles);

  // the world monitor measures every pair closer than one robot diameter exactly (so any
  // contact is found; farther pairs count as "at least the margin"); the T-space monitor every
  // pair closer than R (> r), so neither can miss a violation
  world_monitor_ =
      std::make_unique<SeparationMonitor>(radii, std::max(2.0 * MaxRadius(scene), 1e-3));
  t_monitor_ =
      std::make_unique<SeparationMonitor>(std::vector<double>(n, 0.0), MaxSensingRadius(scene));
  // the obstacle monitor measures every robot-obstacle pair within the barrier's sensing
  // clearance R exactly (R > r, so a clearance at or below r cannot be missed)
  if (!scene.controller.obstacles.empty()) {
    const ObstacleGains& gains = scene.controller.obstacles.gains;
    obstacle_monitor_ = std::make_unique<ObstacleMonitor>(scene.controller.obstacles.obstacles,
                                                          radii, std::max(gains.R, gains.r));
  }
  disturbance_ = MakeDisturbances(scene.disturbance, n, scene.dim, DeriveSeed(scene.seed, 0xd157));
  ctrl_ = MakeControllerData(scene.controller);
  x_.resize(n);
  v_.resize(n);
  tau_d_.assign(n, Vec3::Zero());
  force_.assign(n, Vec3::Zero());
  tau_applied_.assign(n, Vec3::Zero());
  T_after_.resize(n);
  violation_.assign(n, 0.0);
  tau_norm_.assign(n, 0.0);
  adaptation_ratio_.assign(n, 0.0);
  tau_saturated_.assign(n, Vec3::Zero());
  tau_previous_.assign(n, Vec3::Zero());
  tau_saturated_norm_.assign(n, 0.0);
  tau_jump_.assign(n, 0.0);
  saturated_.assign(n, 0);

  ReadState();
  x_step_ = x_;
  v_step_ = v_;
}

Simulation::~Simulation() = default;

void Simulation::ReadState() { world_->ReadState(x_, v_); }

Simulation::Separation Simulation::MeasureSeparation(const std::vector<Vec3>& x, double t,
                                                     std::optional<std::string>& reason) {
  // independent of the controller and of Bullet: FCL on the positions read back
  Separation out;
  const SeparationReport world = world_monitor_->Check(x);
  out.min_clearance_world = world.min_clearance;
  out.clearance_exact = world.exact;
  out.penetrating_pairs = world.penetrating_pairs;
  if (obstacle_monitor_) {
    // FCL's narrowphase on the real shapes, independent of the controller's analytic distance
    const ObstacleClearanceReport obstacles = obstacle_monitor_->Check(x, t);
    if (obstacles.exact) out.min_clearance_obstacles = obstacles.min_clearance;
    out.obstacle_contact_pairs = obstacles.contact_pairs;
    const double r = scene_.controller.obstacles.gains.r;
    if (obstacles.exact && obstacles.min_clearance <= r) {
      const int k = obstacles.obstacle;
      reason = "robot " + std::to_string(obstacles.robot) + " came within " + Format(r) +
               " m of obstacle " + std::to_string(k) + " (" +
               ObstacleShapeName(scene_.controller.obstacles.obstacles[k].shape) + "): clearance " +
               Format(obstacles.min_clearance) + " m (FCL) at t = " + Format(t) + " s";
      return out;
    }
  }
  RegionFrame frame;
  try {
    frame = EvaluateMotion(scene_.controller.motion, t);
  } catch (const SingularTransformError& e) {
    reason = e.what();
    return out;
  }
  for (size_t i = 0; i < x.size(); ++i) T_after_[i] = frame.A * (x[i] - frame.origin);
  const SeparationReport t_space = t_monitor_->Check(T_after_);
  out.min_sep_T = t_space.min_clearance;
  const double r = safe_distance_r_;
  if (t_space.exact && t_space.min_clearance <= r)
    reason = "robots " + std::to_string(t_space.pair_i) + " and " + std::to_string(t_space.pair_j) +
             " came within the safe distance r = " + Format(r) + " in T space (distance " +
             Format(t_space.min_clearance) + ") at t = " + Format(t) + " s";
  return out;
}

void Simulation::CheckFinalSeparation() {
  std::optional<std::string> reason;
  separation_ = MeasureSeparation(x_, time_, reason);
  if (reason && !stop_reason_) stop_reason_ = reason;
}

bool Simulation::PrepareControl() {
  if (control_ready_) return !control_failure_;
  control_ready_ = true;
  control_failure_.reset();
  const ControllerModel& model = scene_.controller;
  const double t = time_;
  StageClock clock(stage_seconds_);
  // tracking terms at (t, x, v), the adaptive laws, the input
  try {
    ComputeTrackingTerms(model, t, x_, v_, ctrl_, parallel_);
  } catch (const SingularTransformError& e) {
    control_failure_ = e.what();
    return false;
  }
  if (ctrl_.safety_violated) {
    control_failure_ = "the controller saw robots " + std::to_string(ctrl_.min_sep_pair[0]) +
                       " and " + std::to_string(ctrl_.min_sep_pair[1]) +
                       " within the safe distance in T space (" + Format(ctrl_.min_sep_T) +
                       ") at t = " + Format(t) + " s";
    return false;
  }
  if (ctrl_.obstacles.violated) {
    const int k = ctrl_.obstacles.min_obstacle;
    control_failure_ = "robot " + std::to_string(ctrl_.obstacles.min_robot) + " came within " +
                       Format(model.obstacles.gains.r) + " m of obstacle " + std::to_string(k) +
                       " (" + ObstacleShapeName(model.obstacles.obstacles[k].shape) +
                       "): clearance " + Format(ctrl_.obstacles.min_clearance) +
                       " m at t = " + Format(t) + " s";
    return false;
  }
  clock.Lap(Stage::kController);
  IntegrateAdaptiveLaws(model, scene_.dt, ctrl_, parallel_);
  clock.Lap(Stage::kAdaptiveLaws);
  ComputeControlInput(model, ctrl_, parallel_);
  clock.Lap(Stage::kController);
  return true;
}

const std::vector<Vec3>& Simulation::ComputeControl() {
  if (stop_reason_) throw std::logic_error("the run has stopped: " + *stop_reason_);
  if (!PrepareControl()) throw std::runtime_error(*control_failure_);
  return ctrl_.tau;
}

bool Simulation::Step() {
  metrics_fresh_ = false;
  if (stop_reason_) return false;
  if (!PrepareControl()) {
    stop_reason_ = control_failure_;
    return false;
  }
  const int n = scene_.n_robots();
  for (int i = 0; i < n; ++i)
    if (!ctrl_.tau[i].allFinite()) {
      stop_reason_ = "non-finite control input at robot " + std::to_string(i) +
                     " at t = " + Format(time_) + " s";
      return false;
    }
  std::copy(ctrl_.tau.begin(), ctrl_.tau.end(), tau_applied_.begin());
  return Advance();
}

bool Simulation::Step(std::span<const Vec3> tau) {
  const int n = scene_.n_robots();
  if (static_cast<int>(tau.size()) != n)
    throw std::invalid_argument("Simulation::Step: tau has " + std::to_string(tau.size()) +
                                " entries, the scene has " + std::to_string(n) + " robots");
  for (int i = 0; i < n; ++i)
    if (!tau[i].allFinite())
      throw std::invalid_argument("Simulation::Step: non-finite input for robot " +
                                  std::to_string(i));
  metrics_fresh_ = false;
  if (stop_reason_) return false;
  // copied first: tau may refer to controller().tau, which PrepareControl may rewrite
  if (tau.data() != tau_applied_.data()) std::copy(tau.begin(), tau.end(), tau_applied_.begin());
  if (scene_.dim == 2)
    for (Vec3& t : tau_applied_) t.z() = 0.0;
  // the built-in law's terms and estimates advance with the state whatever input is applied
  if (!PrepareControl()) {
    stop_reason_ = control_failure_;
    return false;
  }
  return Advance();
}

bool Simulation::Advance() {
  const double t = time_;
  x_step_ = x_;
  v_step_ = v_;
  const bool checked = step_ % scene_.monitor.check_every == 0;
  ApplyForces(t);
  UpdateMetrics();
  // the safety net for non-finite values anywhere (an overflowing region, estimates, the
  // input): stop with the reason rather than write inf or NaN
  if (std::optional<std::string> what = NonFiniteValue(metrics_, ctrl_, violation_)) {
    stop_reason_ = "non-finite " + *what + " at t = " + Format(t) + " s";
    return false;
  }
  StartMonitors(t);
  const bool ok = StepPhysics();
  if (pool_) pool_->WaitAsync();  // the separation check of x(t) overlapped the physics step
  stage_seconds_[static_cast<int>(Stage::kMonitors)] += monitor_seconds_;
  monitor_seconds_ = 0.0;
  if (!ok) return false;
  if (monitor_reason_) stop_reason_ = monitor_reason_;
  metrics_.min_sep_T = separation_.min_sep_T;
  metrics_.min_clearance_world = separation_.min_clearance_world;
  metrics_.clearance_exact = separation_.clearance_exact;
  metrics_.penetrating_pairs = separation_.penetrating_pairs;
  metrics_.separation_checked = checked;
  metrics_.min_clearance_obstacles = separation_.min_clearance_obstacles;
  metrics_.obstacle_contact_pairs = separation_.obstacle_contact_pairs;
  metrics_fresh_ = true;
  return !stop_reason_;
}

void Simulation::ApplyForces(double t) {
  // the paper's model M xdd + eta xd + tau_d = tau, split across the pool like the controller
  StageClock clock(stage_seconds_);
  const int n = scene_.n_robots();
  parallel_(n, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      tau_d_[i] = disturbance_[i].Eval(t);
      // the plant receives sat(tau) (tau itself when the robot has no max_force)
      const double max_force = scene_.controller.gains[i].max_force;
      tau_saturated_[i] = SaturateInput(tau_applied_[i], max_force);
      saturated_[i] = tau_applied_[i].norm() > max_force ? 1 : 0;
      force_[i] = tau_saturated_[i] - scene_.robots[i].damping * v_[i] - tau_d_[i];
    }
  });
  clock.Lap(Stage::kForces);
}

void Simulation::StartMonitors(double t) {
  // check the separation of x(t): on a worker thread, when there is one, while the physics
  // steps (the monitor only reads the snapshot x_step_, so the result cannot depend on timing)
  if (step_ % scene_.monitor.check_every != 0) return;
  monitor_time_ = t;
  const TaskRef task([](void* self) { static_cast<Simulation*>(self)->RunMonitors(); }, this);
  if (pool_)
    pool_->Async(task);
  else
    task();
}

void Simulation::RunMonitors() {
  const Clock::time_point start = Clock::now();
  monitor_reason_.reset();
  separation_ = MeasureSeparation(x_step_, monitor_time_, monitor_reason_);
  monitor_seconds_ = std::chrono::duration<double>(Clock::now() - start).count();
}

bool Simulation::StepPhysics() {
  // step Bullet (the moving obstacles placed at the step's start time) and read the new state
  StageClock clock(stage_seconds_);
  const int n = scene_.n_robots();
  world_->PlaceObstacles(time_);
  world_->ApplyForces(force_);
  world_->Step();
  ++step_;
  time_ = static_cast<double>(step_) * scene_.dt;
  control_ready_ = false;
  ReadState();
  bool ok = true;
  for (int i = 0; i < n && ok; ++i) {
    if (!x_[i].allFinite() || !v_[i].allFinite()) {
      stop_reason_ =
          "non-finite state of robot " + std::to_string(i) + " at t = " + Format(time_) + " s";
      ok = false;
    } else if (x_[i].norm() > scene_.monitor.bounds) {
      stop_reason_ = "robot " + std::to_string(i) + " left the bounds (" +
                     Format(scene_.monitor.bounds) + " m from the origin) at t = " + Format(time_) +
                     " s";
      ok = false;
    }
  }
  clock.Lap(Stage::kPhysics);
  return ok;
}

void Simulation::UpdateMetrics() {
  // metrics of the state at the step's start time and the input held over the step: per-robot
  // figures split across the pool, reduced serially in index order
  StageClock clock(stage_seconds_);
  const int n = scene_.n_robots();
  parallel_(n, [&](int begin, int end) {
    const double dt = scene_.dt;
    for (int i = begin; i < end; ++i) {
      tau_norm_[i] = tau_applied_[i].norm();
      tau_saturated_norm_[i] = tau_saturated_[i].norm();
      tau_jump_[i] = has_previous_input_ ? (tau_applied_[i] - tau_previous_[i]).norm() : 0.0;
      violation_[i] = ctrl_.max_row[i] > 0.0
                          ? RegionWorldDistance(scene_.controller.region, ctrl_.frame, x_[i])
                          : 0.0;
      adaptation_ratio_[i] = scene_.controller.gains[i].k_theta *
                             Regressor(scene_.controller, ctrl_, i).squaredNorm() * dt * dt /
                             scene_.robots[i].mass;
    }
  });
  StepMetrics m;
  m.time = time_;
  m.max_row = -std::numeric_limits<double>::infinity();
  double sum_tau = 0.0;
  for (int i = 0; i < n; ++i) {
    m.max_tau = std::max(m.max_tau, tau_norm_[i]);
    sum_tau += tau_norm_[i];
    m.max_row = std::max(m.max_row, ctrl_.max_row[i]);
    m.max_violation = std::max(m.max_violation, violation_[i]);
    m.n_inside += violation_[i] <= scene_.inside_tolerance;
    m.n_inside_strict += ctrl_.max_row[i] <= 0.0;
    m.max_s = std::max(m.max_s, ctrl_.s[i].norm());
    m.max_dzeta = std::max(m.max_dzeta, ctrl_.dzeta[i].norm());
    m.adaptation_step_ratio = std::max(m.adaptation_step_ratio, adaptation_ratio_[i]);
    m.max_tau_applied = std::max(m.max_tau_applied, tau_saturated_norm_[i]);
    m.n_saturated += saturated_[i];
    m.max_tau_jump = std::max(m.max_tau_jump, tau_jump_[i]);
  }
  std::copy(tau_applied_.begin(), tau_applied_.end(), tau_previous_.begin());
  has_previous_input_ = true;
  m.mean_tau = n > 0 ? sum_tau / n : 0.0;
  if (!scene_.controller.obstacles.empty())
    m.min_clearance_obstacles_controller = ctrl_.obstacles.min_clearance;
  metrics_ = m;  // the separation fields are filled in when the monitor has finished
  clock.Lap(Stage::kMetrics);
}

RunSummary RunScene(const Scene& scene, std::vector<RunObserver*> observers,
                    const SimulationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  RunSummary summary;
  summary.scene = scene.name;
  summary.controller = ControllerName(scene.controller.kind);
  summary.dim = scene.dim;
  summary.n_robots = scene.n_robots();
  summary.duration = scene.duration;
  summary.dt = scene.dt;
  summary.seed = scene.seed;
  summary.inside_tolerance = scene.inside_tolerance;
  summary.safe_distance_r = MinSafeDistance(scene);
  summary.min_sep_T = std::numeric_limits<double>::infinity();
  summary.min_sep_T_controller = std::numeric_limits<double>::infinity();
  summary.min_clearance_world = std::numeric_limits<double>::infinity();

  summary.has_obstacles = !scene.controller.obstacles.empty();
  summary.obstacle_safe_clearance = scene.controller.obstacles.gains.r;
  Simulation sim(scene, options);
  const long total = scene.steps();
  std::optional<double> last_not_inside, last_not_inside_strict;
  bool warned_adaptation = false;
  double recording_seconds = 0.0;
  StepMetrics last;
  last.max_row = 0.0;
  for (const RobotGains& g : scene.controller.gains)
    summary.actuator_limited = summary.actuator_limited || std::isfinite(g.max_force);
  std::vector<long> saturated_run(scene.n_robots(), 0);  // current episode per robot, steps
  long saturated_robot_steps = 0, robot_steps = 0, longest_run = 0;
  while (sim.step_index() < total) {
    const bool ok = sim.Step();
    // the controller's obstacle clearance of the step, also of a step that stopped on it
    if (summary.has_obstacles && sim.controller().obstacles.clearance.size() > 0)
      summary.min_clearance_obstacles_controller = std::min(
          summary.min_clearance_obstacles_controller, sim.controller().obstacles.min_clearance);
    if (sim.step_metrics_fresh()) {
      const StepMetrics& m = sim.metrics();
      last = m;
      summary.peak_tau_applied = std::max(summary.peak_tau_applied, m.max_tau_applied);
      summary.peak_tau_jump = std::max(summary.peak_tau_jump, m.max_tau_jump);
      summary.tau_jump_steps += m.max_tau_jump > kTauJumpThreshold;
      saturated_robot_steps += m.n_saturated;
      robot_steps += summary.n_robots;
      if (summary.actuator_limited)
        for (int i = 0; i < summary.n_robots; ++i) {
          saturated_run[i] = sim.saturated()[i] ? saturated_run[i] + 1 : 0;
          longest_run = std::max(longest_run, saturated_run[i]);
        }
      if (m.max_tau > summary.peak_tau_norm) {
        summary.peak_tau_norm = m.max_tau;
        summary.peak_tau_time = m.time;
      }
      if (m.n_inside < summary.n_robots) last_not_inside = m.time;
      if (m.n_inside_strict < summary.n_robots) last_not_inside_strict = m.time;
      summary.min_sep_T = std::min(summary.min_sep_T, m.min_sep_T);
      summary.min_sep_T_controller =
          std::min(summary.min_sep_T_controller, sim.controller().min_sep_T);
      if (m.min_clearance_world < summary.min_clearance_world) {
        summary.min_clearance_world = m.min_clearance_world;
        summary.min_clearance_exact = m.clearance_exact;
      }
      // once per checked step: with monitor.check_every = k the monitors' figures are held
      // over the k - 1 unchecked steps and would otherwise count k times
      summary.collision_steps += m.separation_checked && m.penetrating_pairs > 0;
      summary.min_clearance_obstacles =
          std::min(summary.min_clearance_obstacles, m.min_clearance_obstacles);
      summary.obstacle_collision_steps += m.separation_checked && m.obstacle_contact_pairs > 0;
      summary.max_adaptation_step_ratio =
          std::max(summary.max_adaptation_step_ratio, m.adaptation_step_ratio);
      if (!warned_adaptation && m.adaptation_step_ratio > 2.0) {
        warned_adaptation = true;
        summary.warnings.push_back("adaptation step ratio k_theta |Y|^2 dt^2 / M reached " +
                                   Format(m.adaptation_step_ratio) + " at t = " + Format(m.time) +
                                   " s (the discrete adaptive law is stable below about 4)");
      }
      const Clock::time_point recording = Clock::now();
      for (RunObserver* o : observers) o->OnStep(sim);
      recording_seconds += std::chrono::duration<double>(Clock::now() - recording).count();
    }
    if (!ok) break;
  }
  const auto end = std::chrono::steady_clock::now();

  for (RunObserver* o : observers) o->OnEnd(sim);
  summary.saturated_fraction =
      robot_steps > 0 ? static_cast<double>(saturated_robot_steps) / robot_steps : 0.0;
  summary.longest_saturation_s = static_cast<double>(longest_run) * scene.dt;
  summary.steps = sim.step_index();
  summary.stage_seconds = sim.stage_seconds();
  summary.stage_seconds[static_cast<int>(Stage::kRecording)] = recording_seconds;
  summary.wall_seconds = std::chrono::duration<double>(end - start).count();
  summary.realtime_factor = summary.wall_seconds > 0.0 ? sim.time() / summary.wall_seconds : 0.0;
  summary.completed = !sim.stop_reason() && sim.step_index() >= total;
  // the separation of the final state, which no step checked
  if (summary.completed) sim.CheckFinalSeparation();
  if (sim.stop_reason()) summary.completed = false;
  const Simulation::Separation& final_sep = sim.separation();
  summary.min_sep_T = std::min(summary.min_sep_T, final_sep.min_sep_T);
  if (final_sep.min_clearance_world < summary.min_clearance_world) {
    summary.min_clearance_world = final_sep.min_clearance_world;
    summary.min_clearance_exact = final_sep.clearance_exact;
  }
  summary.min_clearance_obstacles =
      std::min(summary.min_clearance_obstacles, final_sep.min_clearance_obstacles);
  summary.obstacle_collision_steps += final_sep.obstacle_contact_pairs > 0;
  summary.final_max_violation = last.max_violation;
  summary.final_max_row = last.max_row;
  summary.final_n_inside = last.n_inside;
  summary.final_n_inside_strict = last.n_inside_strict;
  summary.final_max_s = last.max_s;
  summary.final_max_dzeta = last.max_dzeta;
  if (summary.completed && last.n_inside == summary.n_robots)
    summary.time_all_inside = last_not_inside ? *last_not_inside + scene.dt : 0.0;
  if (summary.completed && last.n_inside_strict == summary.n_robots)
    summary.time_all_inside_strict =
        last_not_inside_strict ? *last_not_inside_strict + scene.dt : 0.0;

  // verdict
  if (sim.stop_reason()) {
    summary.failure_reason = "stopped: " + *sim.stop_reason();
  } else if (!summary.time_all_inside) {
    summary.failure_reason = std::to_string(summary.n_robots - last.n_inside) + " of " +
                             std::to_string(summary.n_robots) +
                             " robots outside the region (beyond the inside tolerance) at the end";
  } else if (summary.collision_steps > 0) {
    summary.failure_reason =
        "robots physically collided in " + std::to_string(summary.collision_steps) + " steps (FCL)";
  } else if (summary.obstacle_collision_steps > 0) {
    summary.failure_reason = "robots touched obstacles in " +
                             std::to_string(summary.obstacle_collision_steps) + " steps (FCL)";
  } else if (!(summary.min_sep_T > summary.safe_distance_r)) {
    summary.failure_reason = "minimum T-space separation " + Format(summary.min_sep_T) +
                             " not above the safe distance r";
  }
  summary.success = !summary.failure_reason;
  return summary;
}

}  // namespace rt
