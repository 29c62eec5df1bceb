#include "app/sim/simulation.h"

#include "app/sim/run_tally.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "app/sim/figures.h"
#include "core/random.h"

namespace rt {

std::string sim_detail::FormatFigure(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

double sim_detail::MinSafeDistance(const Scene& scene) {
  double r = std::numeric_limits<double>::infinity();
  for (const RobotGains& g : scene.controller.gains) r = std::min(r, g.r);
  return r;
}

namespace {

using sim_detail::MinSafeDistance;
std::string Format(double value) { return sim_detail::FormatFigure(value); }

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
  /// Starts the next lap now (the time since the last lap goes to no stage).
  void Restart() { last_ = Clock::now(); }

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
  monitor_order_ = sim_options.monitor_order;
  // with obstacles too: the mesh query allocates nothing on a thread's first call, so the worker
  // may take the obstacle monitor's part
  const bool overlap = threads > 1 && n >= sim_options.overlap_monitors_min_robots;
  // the overlap's worker spins across a whole step (about 50 us at 49 robots), so it is awake
  // when the next step posts its task; with the default 5 us spin it slept between every two
  // steps (docs/performance.md)
  if (split_loops)
    pool_ = std::make_unique<ThreadPool>(threads);
  else if (overlap)
    pool_ = std::make_unique<ThreadPool>(2, kOverlapSpin);
  if (split_loops) parallel_ = pool_->AsParallelFor();
  loops_on_pool_ = split_loops;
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
  options.bullet_shortcuts = sim_options.bullet_fast_path;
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
  tau_d_next_.assign(n, Vec3::Zero());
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

Simulation::~Simulation() {
  // a step left by an exception may still have its monitor task running on the pool
  if (pool_ && async_outstanding_) try {
      pool_->WaitAsync();
    } catch (...) {
    }
}

void Simulation::ReadState() { world_->ReadState(x_, v_); }

void Simulation::MeasureWorld(const std::vector<Vec3>& x, double t, WorldPart& out) {
  // independent of the controller and of Bullet: FCL on the positions read back
  const Clock::time_point start = Clock::now();
  out = WorldPart{};
  try {
    const SeparationReport world = world_monitor_->Check(x);
    out.separation.min_clearance_world = world.min_clearance;
    out.separation.clearance_exact = world.exact;
    out.separation.penetrating_pairs = world.penetrating_pairs;
    if (obstacle_monitor_) {
      // FCL's narrowphase on the real shapes, independent of the controller's analytic distance
      const ObstacleClearanceReport obstacles = obstacle_monitor_->Check(x, t);
      if (obstacles.exact) out.separation.min_clearance_obstacles = obstacles.min_clearance;
      out.separation.obstacle_contact_pairs = obstacles.contact_pairs;
      const double r = scene_.controller.obstacles.gains.r;
      if (obstacles.exact && obstacles.min_clearance <= r) {
        const int k = obstacles.obstacle;
        out.reason = "robot " + std::to_string(obstacles.robot) + " came within " + Format(r) +
                     " m of obstacle " + std::to_string(k) + " (" +
                     ObstacleShapeName(scene_.controller.obstacles.obstacles[k].shape) +
                     "): clearance " + Format(obstacles.min_clearance) +
                     " m (FCL) at t = " + Format(t) + " s";
      }
    }
  } catch (...) {
    out.error = std::current_exception();
  }
  out.seconds = std::chrono::duration<double>(Clock::now() - start).count();
}

void Simulation::MeasureTSpace(const std::vector<Vec3>& x, double t, TSpacePart& out) {
  const Clock::time_point start = Clock::now();
  out = TSpacePart{};
  try {
    RegionFrame frame;
    bool singular = false;
    try {
      frame = EvaluateMotion(scene_.controller.motion, t);
    } catch (const SingularTransformError& e) {
      out.reason = e.what();
      singular = true;
    }
    if (!singular) {
      for (size_t i = 0; i < x.size(); ++i) T_after_[i] = frame.A * (x[i] - frame.origin);
      const SeparationReport t_space = t_monitor_->Check(T_after_);
      out.min_sep_T = t_space.min_clearance;
      const double r = safe_distance_r_;
      if (t_space.exact && t_space.min_clearance <= r)
        out.reason = "robots " + std::to_string(t_space.pair_i) + " and " +
                     std::to_string(t_space.pair_j) +
                     " came within the safe distance r = " + Format(r) + " in T space (distance " +
                     Format(t_space.min_clearance) + ") at t = " + Format(t) + " s";
    }
  } catch (...) {
    out.error = std::current_exception();
  }
  out.seconds = std::chrono::duration<double>(Clock::now() - start).count();
}

Simulation::Separation Simulation::MergeSeparation(const WorldPart& world,
                                                   const TSpacePart& t_space,
                                                   std::optional<std::string>& reason) {
  // as if measured one after the other, the world first: an error or an obstacle reason there
  // ends the measurement, and the T-space part (possibly measured alongside) is not used
  if (world.error) std::rethrow_exception(world.error);
  Separation out = world.separation;
  if (world.reason) {
    reason = world.reason;
    return out;
  }
  if (t_space.error) std::rethrow_exception(t_space.error);
  out.min_sep_T = t_space.min_sep_T;
  reason = t_space.reason;
  return out;
}

bool Simulation::MeasureInOrder(const std::vector<Vec3>& x, double t, WorldPart& world,
                                TSpacePart& t_space) {
  MeasureWorld(x, t, world);
  if (world.error || world.reason) return false;  // MergeSeparation would not read the T part
  MeasureTSpace(x, t, t_space);
  return true;
}

void Simulation::CheckFinalSeparation() {
  std::optional<std::string> reason;
  WorldPart world;
  TSpacePart t_space;
  MeasureInOrder(x_, time_, world, t_space);
  separation_ = MergeSeparation(world, t_space, reason);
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
  if (!loops_on_pool_) StartMonitors(time_);
  try {
    if (!PrepareControl()) {
      SettleWorker();
      stop_reason_ = control_failure_;
      return false;
    }
    const int n = scene_.n_robots();
    for (int i = 0; i < n; ++i)
      if (!ctrl_.tau[i].allFinite()) {
        SettleWorker();
        stop_reason_ = "non-finite control input at robot " + std::to_string(i) +
                       " at t = " + Format(time_) + " s";
        return false;
      }
    std::copy(ctrl_.tau.begin(), ctrl_.tau.end(), tau_applied_.begin());
    return Advance();
  } catch (...) {
    SettleWorker();
    throw;
  }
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
  if (!loops_on_pool_) StartMonitors(time_);
  try {
    // the built-in law's terms and estimates advance with the state whatever input is applied
    if (!PrepareControl()) {
      SettleWorker();
      stop_reason_ = control_failure_;
      return false;
    }
    return Advance();
  } catch (...) {
    SettleWorker();
    throw;
  }
}

bool Simulation::Advance() {
  const double t = time_;
  const bool checked = step_ % scene_.monitor.check_every == 0;
  ApplyForces(t);
  UpdateMetrics();
  // the safety net for non-finite values anywhere (an overflowing region, estimates, the
  // input): stop with the reason rather than write inf or NaN
  if (std::optional<std::string> what = NonFiniteValue(metrics_, ctrl_, violation_)) {
    SettleWorker();
    x_step_ = x_;  // positions() is the state at the step's start, as after a physics step
    v_step_ = v_;
    stop_reason_ = "non-finite " + *what + " at t = " + Format(t) + " s";
    return false;
  }
  // with the loops on the pool its worker is free only now (as before the early start)
  if (loops_on_pool_) StartMonitors(t);
  const bool ok = StepPhysics();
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
  // the disturbances tau_d(t): given to the worker at the step's start (whichever thread
  // claims them first evaluates them into tau_d_next_), else evaluated in the loop below
  const bool given = disturbance_posted_;
  if (given) {
    disturbance_posted_ = false;
    if (!disturbance_claimed_.exchange(true, std::memory_order_acq_rel)) {
      EvaluateDisturbances(t);
    } else {
      // the worker began them: wait for it (timed only when it really waits)
      if (disturbance_ready_.Load() == disturbance_round_) {
        const Clock::time_point wait = Clock::now();
        disturbance_ready_.AwaitChange(disturbance_round_);
        overlap_governor_.Waited(std::chrono::duration<double>(Clock::now() - wait).count());
      }
      // written by the worker before it bumped disturbance_ready_ (release), read after the
      // acquiring load above
      overlap_governor_.Saved(disturbance_seconds_);
    }
    tau_d_.swap(tau_d_next_);
  }
  parallel_(n, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      if (!given) tau_d_[i] = disturbance_[i].Eval(t);
      // the plant receives sat(tau) (tau itself when the robot has no max_force)
      // |tau| once: for sat(tau), the saturation flag and the metrics' max_tau / mean_tau
      const double max_force = scene_.controller.gains[i].max_force;
      const double tau_norm = tau_applied_[i].norm();
      tau_norm_[i] = tau_norm;
      tau_saturated_[i] = SaturateInput(tau_applied_[i], max_force, tau_norm);
      saturated_[i] = tau_norm > max_force ? 1 : 0;
      force_[i] = tau_saturated_[i] - scene_.robots[i].damping * v_[i] - tau_d_[i];
    }
  });
  clock.Lap(Stage::kForces);
}

void Simulation::StartMonitors(double t) {
  // check the separation of x(t) on a worker thread, when there is one, from the start of the
  // step until Bullet has stepped (the task reads x_, which nothing writes before
  // FinishMonitors, and its own scratch; so the result cannot depend on timing). Without a
  // worker FinishMonitors runs it in place, where the step needs it.
  // At the step's start (loops serial) the task also evaluates the step's disturbances,
  // which ApplyForces takes.
  monitor_started_ = false;
  monitor_posted_ = false;
  disturbance_posted_ = false;
  const bool check = step_ % scene_.monitor.check_every == 0;
  if (check) {
    monitor_time_ = t;
    monitor_started_ = true;
  }
  if (!pool_ || (!check && loops_on_pool_)) return;
  // a loaded machine: after a window of steps in which the worker was mostly absent, or the
  // waits for it cost more than half of what it saved, every part runs in place for a while
  // (the results are the same either way)
  if (!loops_on_pool_ && overlap_governor_.BeginStep(step_)) return;
  if (async_outstanding_) {
    // the worker has not yet come back from a task this thread took over (a loaded machine):
    // this step's parts run in place
    if (!pool_->AsyncDone()) {
      overlap_governor_.Absent();
      return;
    }
    pool_->WaitAsync();  // returns at once
    async_outstanding_ = false;
  }
  // whichever thread claims a part first runs it: the worker, or this thread when the worker
  // has not begun it by the time it is needed (never slower than no worker)
  job_monitors_ = check;
  job_disturbances_ = !loops_on_pool_;
  switch (monitor_order_) {
    case SimulationOptions::MonitorOrder::kLongerFirst:
      job_t_space_first_ = t_space_longer_;
      break;
    case SimulationOptions::MonitorOrder::kWorldFirst:
      job_t_space_first_ = false;
      break;
    case SimulationOptions::MonitorOrder::kTSpaceFirst:
      job_t_space_first_ = true;
      break;
  }
  job_time_ = t;
  world_claimed_.store(false, std::memory_order_relaxed);
  t_space_claimed_.store(false, std::memory_order_relaxed);
  disturbance_claimed_.store(false, std::memory_order_relaxed);
  disturbance_round_ = disturbance_ready_.Load();  // the worker sets round + 1 when done
  pool_->Async(TaskRef(
      [](void* self) {
        auto& sim = *static_cast<Simulation*>(self);
        if (sim.job_disturbances_ &&
            !sim.disturbance_claimed_.exchange(true, std::memory_order_acq_rel)) {
          const Clock::time_point start = Clock::now();
          sim.EvaluateDisturbances(sim.job_time_);
          sim.disturbance_seconds_ = std::chrono::duration<double>(Clock::now() - start).count();
          sim.disturbance_ready_.Set(sim.disturbance_round_ + 1);
        }
        if (!sim.job_monitors_) return;
        if (sim.job_t_space_first_) sim.ClaimTSpacePart(true);
        sim.ClaimWorldPart(true);
        sim.ClaimTSpacePart(true);
      },
      this));
  monitor_posted_ = check;
  disturbance_posted_ = job_disturbances_;
  async_outstanding_ = true;
}

void Simulation::SettleWorker() {
  // a step that ends early leaves the worker nothing it could still write: every part it has
  // not begun is claimed here, and the parts it has begun are waited for
  if (disturbance_posted_) {
    disturbance_posted_ = false;
    if (disturbance_claimed_.exchange(true, std::memory_order_acq_rel))
      disturbance_ready_.AwaitChange(disturbance_round_);
  }
  FinishMonitors(false);
}

void Simulation::EvaluateDisturbances(double t) {
  const int n = scene_.n_robots();
  for (int i = 0; i < n; ++i) tau_d_next_[i] = disturbance_[i].Eval(t);
}

void Simulation::FinishMonitors(bool use) {
  // the step's separation is taken (into separation_, the stop reason) only when the step got
  // as far as the physics; a step stopped earlier keeps the last one, as if never checked
  if (!monitor_started_) return;
  monitor_started_ = false;
  bool ran_world = false, ran_t_space = false;
  if (monitor_posted_) {
    // the parts the worker has not begun run here (when used), first the one the worker
    // begins with last. Then wait for the parts the worker took.
    bool worker_world = false, worker_t_space = false;
    if (job_t_space_first_) {
      worker_world = ClaimWorldPart(use);
      worker_t_space = ClaimTSpacePart(use);
    } else {
      worker_t_space = ClaimTSpacePart(use);
      worker_world = ClaimWorldPart(use);
    }
    if (worker_world || worker_t_space) {
      // timed only when it really waits
      if (pool_->AsyncDone()) {
        pool_->WaitAsync();  // returns at once
      } else {
        const Clock::time_point wait = Clock::now();
        pool_->WaitAsync();
        overlap_governor_.Waited(std::chrono::duration<double>(Clock::now() - wait).count());
      }
      async_outstanding_ = false;
      // the worker's own time for its parts
      overlap_governor_.Saved((worker_world ? world_part_.seconds : 0.0) +
                              (worker_t_space ? t_space_part_.seconds : 0.0));
    }
    ran_world = worker_world || use;
    ran_t_space = worker_t_space || use;
  } else if (use) {
    // no worker: one after the other
    ran_world = true;
    ran_t_space = MeasureInOrder(x_, monitor_time_, world_part_, t_space_part_);
  }
  monitor_posted_ = false;
  if (loops_on_pool_ && async_outstanding_) {
    pool_->WaitAsync();  // the next step's loops need every worker idle
    async_outstanding_ = false;
  }
  stage_seconds_[static_cast<int>(Stage::kMonitors)] +=
      (ran_world ? world_part_.seconds : 0.0) + (ran_t_space ? t_space_part_.seconds : 0.0);
  // the longer part first (the worker begins with it, this thread takes the other after the
  // physics): on step_benchmark's 10,000-robot grid the T-space part takes about twice the
  // world part. Only who measures a part depends on this, never its result.
  if (ran_world && ran_t_space) t_space_longer_ = t_space_part_.seconds > world_part_.seconds;
  if (!use) return;
  std::optional<std::string> reason;
  separation_ = MergeSeparation(world_part_, t_space_part_, reason);
  monitor_reason_ = std::move(reason);
}

void Simulation::RunWorldPart() { MeasureWorld(x_, monitor_time_, world_part_); }

void Simulation::RunTSpacePart() { MeasureTSpace(x_, monitor_time_, t_space_part_); }

bool Simulation::ClaimWorldPart(bool run) {
  const bool taken = world_claimed_.exchange(true, std::memory_order_acq_rel);
  if (!taken && run) RunWorldPart();
  return taken;
}

bool Simulation::ClaimTSpacePart(bool run) {
  const bool taken = t_space_claimed_.exchange(true, std::memory_order_acq_rel);
  if (!taken && run) RunTSpacePart();
  return taken;
}

bool Simulation::StepPhysics() {
  // step Bullet (the moving obstacles placed at the step's start time) and read the new state
  StageClock clock(stage_seconds_);
  const int n = scene_.n_robots();
  world_->PlaceObstacles(time_);
  world_->ApplyForces(force_);
  world_->Step();
  clock.Lap(Stage::kPhysics);
  FinishMonitors(true);  // before x_ is overwritten: the monitors check x(t)
  clock.Restart();
  ++step_;
  time_ = static_cast<double>(step_) * scene_.dt;
  control_ready_ = false;
  // x(t) becomes positions() by swapping buffers (no copy); ReadState writes every entry of
  // the other buffer
  x_step_.swap(x_);
  v_step_.swap(v_);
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
      // tau_norm_ is filled by ApplyForces; sat(tau) is tau itself (bit for bit) unless saturated
      tau_saturated_norm_[i] = saturated_[i] ? tau_saturated_[i].norm() : tau_norm_[i];
      tau_jump_[i] = has_previous_input_ ? (tau_applied_[i] - tau_previous_[i]).norm() : 0.0;
      // RegionWorldDistance(region, frame, x_i), which the controller took from its own rows
      violation_[i] = ctrl_.max_row[i] > 0.0 ? ctrl_.region_distance[i] : 0.0;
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
    m.max_s = std::max(m.max_s, ctrl_.s_norm[i]);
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

namespace {

/// Steps `sim` to its end or to a stop, the tally and the observers after every step whose
/// metrics are fresh; returns the observers' wall seconds.
double StepToEnd(Simulation& sim, RunTally& tally, const std::vector<RunObserver*>& observers) {
  const long total = sim.scene().steps();
  double recording_seconds = 0.0;
  while (sim.step_index() < total) {
    const bool ok = sim.Step();
    tally.OnStep(sim);
    if (sim.step_metrics_fresh()) {
      const Clock::time_point recording = Clock::now();
      for (RunObserver* o : observers) o->OnStep(sim);
      recording_seconds += std::chrono::duration<double>(Clock::now() - recording).count();
    }
    if (!ok) break;
  }
  return recording_seconds;
}

}  // namespace

RunSummary RunScene(const Scene& scene, std::vector<RunObserver*> observers,
                    const SimulationOptions& options) {
  const Clock::time_point start = Clock::now();
  RunTally tally(scene);
  Simulation sim(scene, options);
  const double recording_seconds = StepToEnd(sim, tally, observers);
  const double wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  for (RunObserver* o : observers) o->OnEnd(sim);
  return tally.Finish(sim, wall_seconds, recording_seconds);
}

}  // namespace rt
