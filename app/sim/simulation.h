#pragma once
/// The closed loop: Bullet bodies with the robots' true parameters, the paper's controller
/// applied as external forces every step, and the FCL separation monitor.
///
/// One step reads as its data flow (MuJoCo's mj_step):
///   read robot states -> compute tracking terms (region motion, potentials, s, Y)
///   -> integrate adaptive laws -> compute control input -> apply forces (tau - eta v - tau_d)
///   -> step Bullet -> check separation (FCL, world and T space) -> update metrics.
/// Observers (recorder, renderer, progress) read a Simulation and never write it.
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/common/thread_pool.h"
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
  double max_s = 0.0;            ///< max_i |s_i|, m/s
  double max_dzeta = 0.0;        ///< max_i |dzeta_i|
  double adaptation_step_ratio = 0.0;  ///< max_i k_theta |Y_i|^2 dt^2 / M_i (stable below ~4)
  /// smallest robot-obstacle clearance the controller sensed (analytic distance minus robot
  /// radius), m; +inf when no robot is within reach of an obstacle (docs/obstacles.md)
  double min_clearance_obstacles = std::numeric_limits<double>::infinity();
  /// the same, measured independently by FCL's narrowphase on the real shapes (ObstacleMonitor),
  /// m; +inf when no robot is within the monitor's margin
  double min_clearance_obstacles_fcl = std::numeric_limits<double>::infinity();
  int obstacle_contact_pairs = 0;  ///< robot-obstacle pairs in contact (FCL clearance <= 0)
};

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
  bool has_obstacles = false;  ///< the scene has obstacles (the two keys below are written)
  double min_clearance_obstacles = std::numeric_limits<double>::infinity();  ///< over the run, m
  double obstacle_safe_clearance = 0.0;  ///< controller.obstacle.r, m
  double min_clearance_obstacles_fcl = std::numeric_limits<double>::infinity();  ///< FCL, m
  long obstacle_collision_steps = 0;  ///< checked steps with a robot-obstacle contact (FCL)
  bool completed = false;             ///< ran for the whole duration
  bool success = false;
  std::optional<std::string> failure_reason;
  std::vector<std::string> warnings;
};

/// How a simulation uses the machine. Results are bit-identical for every setting.
struct SimulationOptions {
  int threads = 0;                 ///< threads for one run; 0: all cores
  int parallel_min_robots = 2000;  ///< below this a run stays on one thread (sync costs more)
};

class Simulation {
 public:
  explicit Simulation(const Scene& scene, const SimulationOptions& options = {});
  ~Simulation();

  /// One closed-loop step of dt. Returns false when the run must stop (reason in stop_reason()).
  bool Step();

  const Scene& scene() const { return scene_; }
  double time() const { return time_; }
  long step_index() const { return step_; }
  const ControllerData& controller() const { return ctrl_; }
  /// State at metrics().time, the start of the last step (what the controller saw).
  const std::vector<Vec3>& positions() const { return x_step_; }
  const std::vector<Vec3>& velocities() const { return v_step_; }
  const std::vector<Vec3>& disturbances() const { return tau_d_; }  ///< of the last step
  const StepMetrics& metrics() const { return metrics_; }
  /// Control input of the last step (ctrl_.tau) and the per-robot world distance to the region.
  const std::vector<double>& robot_violation() const { return violation_; }
  const std::optional<std::string>& stop_reason() const { return stop_reason_; }
  /// True when the last Step() got as far as computing the control input (metrics() is its).
  bool step_metrics_fresh() const { return metrics_fresh_; }

  /// Separation of the current state x(time()) as the monitors last measured it.
  struct Separation {
    double min_sep_T = std::numeric_limits<double>::infinity();
    double min_clearance_world = std::numeric_limits<double>::infinity();
    bool clearance_exact = false;
    int penetrating_pairs = 0;
    double min_clearance_obstacles_fcl = std::numeric_limits<double>::infinity();
    int obstacle_contact_pairs = 0;
  };
  const Separation& separation() const { return separation_; }
  /// Measures the separation of the current state (after the last step): the final state of
  /// a run, which no further step would check.
  void CheckFinalSeparation();

 private:
  void ReadState();
  /// Both monitors on positions x at time t; a T-space violation goes to `reason`.
  Separation MeasureSeparation(const std::vector<Vec3>& x, double t,
                               std::optional<std::string>& reason);
  bool ControlAndPhysics();
  void UpdateMetrics();

  const Scene& scene_;
  const double safe_distance_r_;  // smallest r over the robots, T units
  std::unique_ptr<ThreadPool> pool_;
  ParallelFor parallel_ = SerialFor;
  std::unique_ptr<BulletWorld> world_;
  std::unique_ptr<SeparationMonitor> world_monitor_, t_monitor_;
  std::unique_ptr<ObstacleMonitor> obstacle_monitor_;  // null without obstacles
  std::vector<RobotDisturbance> disturbance_;
  ControllerData ctrl_;
  std::vector<Vec3> x_, v_, x_step_, v_step_, tau_d_, force_, T_after_;
  std::vector<double> violation_, tau_norm_, adaptation_ratio_;
  double time_ = 0.0;
  long step_ = 0;
  StepMetrics metrics_;
  bool metrics_fresh_ = false;
  Separation separation_;
  std::optional<std::string> monitor_reason_;
  std::optional<std::string> stop_reason_;
};

/// Observer of a run: called after every step (and once before the first with step 0).
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void OnStep(const Simulation& sim) = 0;
};

/// Runs a scene to its end or to a stop, keeping the summary's running figures.
RunSummary RunScene(const Scene& scene, std::vector<RunObserver*> observers = {},
                    const SimulationOptions& options = {});

}  // namespace rt
