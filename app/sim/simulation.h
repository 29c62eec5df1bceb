#pragma once
/// The closed loop: Bullet bodies with the robots' true parameters, the paper's controller
/// applied as external forces every step, and the FCL separation monitor.
///
/// One step reads as its data flow (MuJoCo's mj_step):
///   read robot states -> compute tracking terms (region motion, potentials, s, Y)
///   -> integrate adaptive laws -> compute control input -> apply forces (tau - eta v - tau_d)
///   -> step Bullet -> check separation (FCL, world and T space) -> update metrics.
/// Observers (recorder, renderer, progress) read a Simulation and never write it.
///
/// The step is split for callers that bring their own input (the Python module, tests):
/// ComputeControl() gives the built-in law's input for the current state without advancing
/// anything, Step(tau) applies any input through the same plant (Bullet, damping,
/// disturbances, monitors, metrics), and Step() is Step(ComputeControl()) bit for bit.
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "app/common/thread_pool.h"
#include "app/sim/overlap_governor.h"
#include "core/controller.h"
#include "core/disturbance.h"
#include "physics/bullet_world.h"
#include "physics/obstacle_monitor.h"
#include "physics/separation_monitor.h"
#include "scenes/scene.h"

namespace rt {

/// Metrics of one step, after the physics step (the values a recorder writes).
struct StepMetrics {
  double time = 0.0;                 ///< s, time of the control input (start of the step)
  double max_tau = 0.0;              ///< max_i |tau_i|, N
  double mean_tau = 0.0;             ///< mean_i |tau_i|, N
  double max_violation = 0.0;        ///< max_i world distance to the region, m
  double max_row = 0.0;              ///< max_i max_l f_l (strict measure; <= 0 is strictly inside)
  int n_inside = 0;                  ///< robots within inside_tolerance of the region
  int n_inside_strict = 0;           ///< robots with every f_l <= 0
  double min_sep_T = 0.0;            ///< min T-space distance between robots (monitor), T units
  double min_clearance_world = 0.0;  ///< min surface clearance (FCL), m
  bool clearance_exact = false;  ///< false: no pair within the margin, clearance is a lower bound
  int penetrating_pairs = 0;     ///< FCL pairs with negative clearance
  bool separation_checked = false;     ///< the monitors checked this step (monitor.check_every)
  double max_s = 0.0;                  ///< max_i |s_i|, m/s
  double max_dzeta = 0.0;              ///< max_i |dzeta_i|
  double adaptation_step_ratio = 0.0;  ///< max_i k_theta |Y_i|^2 dt^2 / M_i (stable below ~4)
  double max_tau_applied = 0.0;        ///< max_i |sat(tau_i)|, N (= max_tau when unlimited)
  int n_saturated = 0;                 ///< robots with |tau_i| > max_force_i
  double max_tau_jump = 0.0;           ///< max_i |tau_i(k) - tau_i(k-1)|, N (0 at the first step)
  /// smallest robot-obstacle clearance measured independently by FCL's narrowphase on the real
  /// shapes (ObstacleMonitor), m; +inf when no robot is within the monitor's margin
  double min_clearance_obstacles = std::numeric_limits<double>::infinity();
  /// the same as the controller sensed it (analytic distance minus robot radius), m; +inf when
  /// no robot is within reach of an obstacle (docs/obstacles.md)
  double min_clearance_obstacles_controller = std::numeric_limits<double>::infinity();
  int obstacle_contact_pairs = 0;  ///< robot-obstacle pairs in contact (FCL clearance <= 0)
};

/// The stages of a step whose wall time is accumulated (MuJoCo's timers): steady_clock reads
/// only, no allocation. kRecording is the observers' time, kept by RunScene.
enum class Stage : int {
  kController,    ///< tracking terms and the control input (core stages 1 and 3)
  kAdaptiveLaws,  ///< the semi-implicit adaptive step (core stage 2)
  kForces,        ///< disturbances and tau - eta v - tau_d per robot
  kPhysics,       ///< Bullet step, state read-back and its checks
  kMonitors,      ///< both FCL separation monitors (the worker's and the caller's time together)
  kMetrics,       ///< per-robot figures and their reduction
  kRecording,     ///< observers (recorder, progress, frames)
  kCount
};
inline constexpr int kStageCount = static_cast<int>(Stage::kCount);
/// Name of a stage as written to summary.json's stage_seconds.
const char* StageName(Stage stage);
/// Accumulated wall seconds per stage.
using StageSeconds = std::array<double, kStageCount>;

/// What a finished (or stopped) run reports: the keys of summary.json.
struct RunSummary {
  std::string scene, controller;
  int dim = 2, n_robots = 0;
  double duration = 0.0, dt = 0.0;
  long steps = 0;  ///< steps actually taken
  uint64_t seed = 0;
  double wall_seconds = 0.0, realtime_factor = 0.0;
  double peak_tau_norm = 0.0;  ///< max over steps and robots of |tau_i|, N
  double peak_tau_time = 0.0;
  std::optional<double> time_all_inside;  ///< from then on every robot stayed inside (tolerant)
  std::optional<double> time_all_inside_strict;
  double final_max_violation = 0.0;  ///< world m
  double final_max_row = 0.0;        ///< strict, in f
  int final_n_inside = 0, final_n_inside_strict = 0;
  double inside_tolerance = 0.0;
  double min_sep_T = 0.0;             ///< monitor, over the run
  double min_sep_T_controller = 0.0;  ///< the controller's own neighbour distances, over the run
  double safe_distance_r = 0.0;
  double min_clearance_world = 0.0;
  bool min_clearance_exact = false;
  long collision_steps = 0;
  double final_max_s = 0.0, final_max_dzeta = 0.0;
  double max_adaptation_step_ratio = 0.0;
  // actuator limits (robots.max_force) and input smoothness
  bool actuator_limited = false;      ///< some robot has a finite max_force
  double peak_tau_applied = 0.0;      ///< max over steps and robots of |sat(tau_i)|, N
  double saturated_fraction = 0.0;    ///< saturated robot-steps / robot-steps
  double longest_saturation_s = 0.0;  ///< longest saturation episode of any robot, s
  double peak_tau_jump = 0.0;         ///< max one-step change max_i |tau_i(k) - tau_i(k-1)|, N
  long tau_jump_steps = 0;            ///< steps whose max_tau_jump exceeds kTauJumpThreshold
  bool has_obstacles = false;         ///< the scene has obstacles (the four keys below are written)
  double min_clearance_obstacles =
      std::numeric_limits<double>::infinity();  ///< FCL, over the run, m
  double min_clearance_obstacles_controller =
      std::numeric_limits<double>::infinity();  ///< analytic, m
  double obstacle_safe_clearance = 0.0;         ///< controller.obstacle.r, m
  long obstacle_collision_steps = 0;  ///< checked steps with a robot-obstacle contact (FCL)
  bool completed = false;             ///< ran for the whole duration
  bool success = false;
  std::optional<std::string> failure_reason;
  std::vector<std::string> warnings;
  StageSeconds stage_seconds{};  ///< wall time per stage over the run (not deterministic)
};

/// One-step input jumps above this (N) are counted in RunSummary::tau_jump_steps.
inline constexpr double kTauJumpThreshold = 5.0;

/// How a simulation uses the machine. Results are bit-identical for every setting.
struct SimulationOptions {
  int threads = 0;                 ///< threads for one run; 0: all cores
  int parallel_min_robots = 2000;  ///< below this a run stays on one thread (sync costs more)
  /// From this many robots (and threads > 1) the separation monitors run on a second thread
  /// from the start of the step until Bullet has stepped, even when the loops stay serial; a
  /// study's runs use threads = 1 (measured: docs/performance.md).
  int overlap_monitors_min_robots = 1;
  /// Which of the two monitor parts (the world check, the T-space check) the second thread
  /// begins with; the calling thread, after Bullet, takes the other first. kLongerFirst: the
  /// one that took longer the last time both ran (measured: docs/performance.md). The
  /// results never depend on it (tests; benchmarks compare the orders).
  enum class MonitorOrder { kLongerFirst, kWorldFirst, kTSpaceFirst };
  MonitorOrder monitor_order = MonitorOrder::kLongerFirst;
  /// false: plain Bullet, every step through Bullet's own loops. true: the fast path for robots
  /// that do not rotate, bit for bit the same (BulletWorldOptions::bullet_shortcuts; on only
  /// where BulletWorld::ShortcutsAvailable()).
  bool bullet_fast_path = true;
};

/// Holds its own copy of the scene: `Simulation sim(LoadSceneFile(...))` is safe.
class Simulation {
 public:
  explicit Simulation(Scene scene, const SimulationOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// The built-in law's input tau_i (N, one per robot) for the current state x(time()),
  /// v(time()): tracking terms, the semi-implicit adaptive step and the input, as Step()
  /// computes them. Advances nothing: time, state, metrics and the estimates the next step
  /// starts from stay as they are, and a second call returns the same values (the terms are
  /// computed once per state and kept; controller() shows them). Throws std::runtime_error
  /// when the law cannot be evaluated at this state (singular region transform, a pair within
  /// r: Step() would stop the run with the same reason) and std::logic_error after a stop.
  const std::vector<Vec3>& ComputeControl();
  /// One closed-loop step of dt with the built-in law: Step(ComputeControl()), bit for bit,
  /// except that a non-finite built-in input stops the run instead of throwing. Returns false
  /// when the run must stop (reason in stop_reason()).
  bool Step();
  /// One step of dt applying `tau` (N, one per robot, z ignored in 2D) through the same plant:
  /// damping, disturbances, Bullet, both monitors, metrics. The built-in law's terms and
  /// adaptive estimates still advance with the state exactly as in Step() (the estimates
  /// follow the measured state, whatever input drove it), so switching back to Step() later
  /// continues the adaptive law without a jump. Throws std::invalid_argument naming the robot
  /// when tau has the wrong size or a non-finite entry (nothing is advanced then).
  bool Step(std::span<const Vec3> tau);

  const Scene& scene() const { return scene_; }
  double time() const { return time_; }
  long step_index() const { return step_; }
  const ControllerData& controller() const { return ctrl_; }
  /// State at metrics().time, the start of the last step (what the controller saw). The
  /// vectors behind positions() and current_positions() trade buffers at every step (no copy):
  /// read them again after a step, do not keep a span or pointer into one across steps.
  const std::vector<Vec3>& positions() const { return x_step_; }
  const std::vector<Vec3>& velocities() const { return v_step_; }
  /// State x(time()), v(time()) after the last step: what the next step's controller sees.
  const std::vector<Vec3>& current_positions() const { return x_; }
  const std::vector<Vec3>& current_velocities() const { return v_; }
  const std::vector<Vec3>& disturbances() const { return tau_d_; }  ///< of the last step
  const StepMetrics& metrics() const { return metrics_; }
  /// The input applied in the last step (the built-in law's ctrl_.tau unless Step(tau) was
  /// given another one), N.
  const std::vector<Vec3>& applied_input() const { return tau_applied_; }
  /// What the plant received in the last step: sat(applied_input()) with each robot's
  /// max_force (docs/saturation.md); applied_input() itself, bit for bit, when unlimited. N.
  const std::vector<Vec3>& saturated_input() const { return tau_saturated_; }
  /// Per robot, 1 when |applied_input()| exceeded max_force in the last step.
  const std::vector<uint8_t>& saturated() const { return saturated_; }
  /// Per-robot world distance to the region at the last step's start.
  const std::vector<double>& robot_violation() const { return violation_; }
  /// Wall seconds per stage accumulated over the steps so far (kRecording stays 0 here).
  const StageSeconds& stage_seconds() const { return stage_seconds_; }
  const std::optional<std::string>& stop_reason() const { return stop_reason_; }
  /// True when the last Step() got as far as computing the control input (metrics() is its).
  bool step_metrics_fresh() const { return metrics_fresh_; }

  /// Separation of the current state x(time()) as the monitors last measured it.
  struct Separation {
    double min_sep_T = std::numeric_limits<double>::infinity();
    double min_clearance_world = std::numeric_limits<double>::infinity();
    bool clearance_exact = false;
    int penetrating_pairs = 0;
    double min_clearance_obstacles = std::numeric_limits<double>::infinity();
    int obstacle_contact_pairs = 0;
  };
  const Separation& separation() const { return separation_; }
  /// Measures the separation of the current state (after the last step): the final state of
  /// a run, which no further step would check.
  void CheckFinalSeparation();

 private:
  void ReadState();
  /// The monitors' two parts, which two threads may measure side by side (each has its own
  /// monitors and scratch): the world part (robot clearances, obstacles) and the T-space part.
  /// An error is kept, not thrown, so that MergeSeparation can keep the order of the two.
  struct WorldPart {
    Separation separation;  // min_sep_T not set
    std::optional<std::string> reason;
    std::exception_ptr error;
    double seconds = 0.0;
  };
  struct TSpacePart {
    double min_sep_T = Separation{}.min_sep_T;
    std::optional<std::string> reason;
    std::exception_ptr error;
    double seconds = 0.0;
  };
  void MeasureWorld(const std::vector<Vec3>& x, double t, WorldPart& out);
  void MeasureTSpace(const std::vector<Vec3>& x, double t, TSpacePart& out);
  /// The separation as the two parts measured one after the other (the world first, which
  /// ends the measurement with its error or an obstacle reason); rethrows the error that
  /// order reaches; the stop reason goes to `reason`.
  static Separation MergeSeparation(const WorldPart& world, const TSpacePart& t_space,
                                    std::optional<std::string>& reason);
  /// Both parts on one thread, the T-space part only when MergeSeparation will read it;
  /// returns whether it was measured.
  bool MeasureInOrder(const std::vector<Vec3>& x, double t, WorldPart& world, TSpacePart& t_space);
  /// The built-in law at the current state, once per state; false (reason in
  /// control_failure_) when it cannot be evaluated.
  bool PrepareControl();
  /// The stages of a step after the input is known (tau_applied_).
  bool Advance();
  void ApplyForces(double t);
  void UpdateMetrics();
  void StartMonitors(double t);
  /// Claims the step's worker parts not yet begun and waits for the begun ones (a step that
  /// ends early, also by an exception).
  void SettleWorker();
  /// Waits for (or, without a worker, runs) the step's monitor task; `use`: take its result.
  void FinishMonitors(bool use);
  void RunWorldPart();   // the monitor task's world part on x_ at monitor_time_
  void RunTSpacePart();  // ... and its T-space part
  // claims the world part for this thread and runs it when `run`; true when the other thread
  // had claimed it first
  bool ClaimWorldPart(bool run);
  bool ClaimTSpacePart(bool run);       // ... the T-space part
  void EvaluateDisturbances(double t);  // tau_d(t) into tau_d_next_
  bool StepPhysics();

  Scene scene_;
  const double safe_distance_r_;  // smallest r over the robots, T units
  std::unique_ptr<ThreadPool> pool_;
  ParallelFor parallel_ = SerialFor;
  bool loops_on_pool_ = false;  // parallel_ runs on pool_ (then the monitors start later)
  std::unique_ptr<BulletWorld> world_;
  std::unique_ptr<SeparationMonitor> world_monitor_, t_monitor_;
  std::unique_ptr<ObstacleMonitor> obstacle_monitor_;  // null without obstacles
  std::vector<RobotDisturbance> disturbance_;
  ControllerData ctrl_;
  std::vector<Vec3> x_, v_, x_step_, v_step_, tau_d_, force_, T_after_, tau_applied_;
  std::vector<double> violation_, tau_norm_, adaptation_ratio_;
  std::vector<double> tau_saturated_norm_, tau_jump_;
  std::vector<Vec3> tau_saturated_, tau_previous_;  // sat(tau); the last step's input
  std::vector<uint8_t> saturated_;
  bool has_previous_input_ = false;
  double time_ = 0.0;
  long step_ = 0;
  StepMetrics metrics_;
  bool metrics_fresh_ = false;
  bool control_ready_ = false;  // ctrl_ holds the built-in law at the current state
  std::optional<std::string> control_failure_;
  StageSeconds stage_seconds_{};
  double monitor_time_ = 0.0;       // s, the time of x_ (x(t)) the monitor task checks
  bool monitor_started_ = false;    // this step checks the separation (StartMonitors)
  bool monitor_posted_ = false;     // ... and its task was given to the worker
  bool async_outstanding_ = false;  // a task given to the worker not yet waited for
  // the posted task's two monitor parts, each taken by the thread that claims it first (the
  // worker, which begins with the part that took longer the last time both ran, or the
  // caller, which begins with the other); each part's result is written by the thread that
  // runs it, and read by the caller after its own run or after WaitAsync
  std::atomic<bool> world_claimed_{false}, t_space_claimed_{false};
  bool t_space_longer_ = false;  // the T-space part took longer the last time both ran
  // each part on its own cache lines: two threads write them at once
  alignas(64) WorldPart world_part_;
  alignas(64) TSpacePart t_space_part_;
  bool disturbance_posted_ = false;  // this step's tau_d was given to the worker
  std::atomic<bool> disturbance_claimed_{false};
  EventCounter disturbance_ready_;  // bumped by the worker when its tau_d_next_ is written
  uint32_t disturbance_round_ = 0;  // its value when the task was posted
  bool job_monitors_ = false, job_disturbances_ = false;  // the posted task's parts
  bool job_t_space_first_ = false;  // ... and their order (t_space_longer_ when posted)
  // how job_t_space_first_ is chosen (SimulationOptions::monitor_order)
  SimulationOptions::MonitorOrder monitor_order_ = SimulationOptions::MonitorOrder::kLongerFirst;
  double job_time_ = 0.0;                                        // s, its step's start time
  static constexpr std::chrono::microseconds kOverlapSpin{250};  // of the overlap's worker
  double disturbance_seconds_ = 0.0;  // the worker's time for tau_d (read after the ready bump)
  // when the parts run in place for a while (runs below parallel_min_robots)
  OverlapGovernor overlap_governor_;
  std::vector<Vec3> tau_d_next_;  // tau_d(t) as the worker evaluates it, swapped into tau_d_
  Separation separation_;
  std::optional<std::string> monitor_reason_;
  std::optional<std::string> stop_reason_;
};

/// Observer of a run: OnStep after every step whose metrics are fresh, OnEnd once when the
/// run has ended (completed or stopped), before RunScene returns.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void OnStep(const Simulation& sim) = 0;
  virtual void OnEnd(const Simulation& sim) { (void)sim; }
};

/// Runs a scene to its end or to a stop, keeping the summary's running figures.
RunSummary RunScene(const Scene& scene, std::vector<RunObserver*> observers = {},
                    const SimulationOptions& options = {});

}  // namespace rt
