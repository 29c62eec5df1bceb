#include "app/sim/scene_checks.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <tuple>
#include <utility>

#include <Eigen/Eigenvalues>

#include "core/controller.h"
#include "core/obstacle.h"

namespace rt {
namespace {

/// The smallest extent of an obstacle's shape (m): a sphere's or capsule's diameter, a box's
/// smallest edge, the smallest side of a polygon's or mesh's bounding box.
double SmallestSize(const Obstacle& o) {
  switch (o.shape) {
    case ObstacleShape::kSphere:
    case ObstacleShape::kCapsule:
      return 2.0 * o.radius;
    case ObstacleShape::kBox: {
      double smallest = std::numeric_limits<double>::infinity();
      for (int k = 0; k < o.dim; ++k) smallest = std::min(smallest, 2.0 * o.half_extents[k]);
      return smallest;
    }
    default: {
      Vec3 lo, hi;
      ObstacleBounds(o, ObstaclePose{}, lo, hi);
      double smallest = std::numeric_limits<double>::infinity();
      for (int k = 0; k < o.dim; ++k) smallest = std::min(smallest, hi[k] - lo[k]);
      return smallest;
    }
  }
}

/// An obstacle that moves farther in one step than its own smallest size or a robot's radius
/// can pass through robots between two steps: the separation monitors and the controller see
/// it only at the steps.
void WarnOfTunnelling(const Scene& scene, std::vector<std::string>& warnings) {
  const std::vector<Obstacle>& obstacles = scene.controller.obstacles.obstacles;
  if (obstacles.empty() || scene.robots.empty()) return;
  double robot_radius = std::numeric_limits<double>::infinity();
  for (const RobotSpec& robot : scene.robots) robot_radius = std::min(robot_radius, robot.radius);
  // the speed of the shape's farthest point: |o'(t)| + |angle'(t)| times its reach, sampled
  const long samples = std::clamp(scene.steps(), 1L, 4096L);
  for (size_t k = 0; k < obstacles.size(); ++k) {
    const Obstacle& o = obstacles[k];
    if (o.motion.IsStatic()) continue;
    Vec3 lo, hi;
    ObstacleBounds(o, ObstaclePose{}, lo, hi);
    double reach_squared = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double far = std::max(std::abs(lo[a]), std::abs(hi[a]));
      reach_squared += far * far;
    }
    const double reach = std::sqrt(reach_squared);
    double speed = 0.0;
    for (long i = 0; i <= samples; ++i) {
      const double t = scene.duration * static_cast<double>(i) / static_cast<double>(samples);
      const ObstaclePose pose = EvaluateObstaclePose(o, t);
      const double angular = std::abs(o.motion.rotation_angle.Eval(t).rate);
      speed = std::max(speed, pose.origin_dot.norm() + angular * reach);
    }
    const double step = speed * scene.dt;
    const double size = SmallestSize(o);
    if (!(step > std::min(size, robot_radius))) continue;
    const std::string than = size <= robot_radius
                                 ? fmt::format("its own smallest size {:.3g} m", size)
                                 : fmt::format("the robots' radius {:.3g} m", robot_radius);
    warnings.push_back(fmt::format(
        "obstacle {} ({}) moves up to {:.3g} m in one step (up to {:.3g} m/s times dt = {:.3g} "
        "s), more than {}: it can pass through robots between two steps unseen (reduce dt or "
        "the obstacle's speed)",
        k, ObstacleShapeName(o.shape), step, speed, scene.dt, than));
  }
}

/// freeze_adaptation acts only when a robot's input saturates: without max_force it never does.
void WarnOfSaturationWithoutLimit(const Scene& scene, std::vector<std::string>& warnings) {
  if (scene.controller.saturation != SaturationMode::kFreezeAdaptation) return;
  const bool limited = std::any_of(scene.controller.gains.begin(), scene.controller.gains.end(),
                                   [](const RobotGains& g) { return std::isfinite(g.max_force); });
  if (!limited)
    warnings.push_back(
        "controller.saturation is freeze_adaptation but no robot has robots.max_force: the input "
        "never saturates, so adaptation is never frozen (set robots.max_force, or saturation: "
        "none)");
}

/// Largest sigma_max(Abar(t))^2 over the run, sampled at 1001 evenly spaced times in
/// [0, duration], and the time it is reached.
std::pair<double, double> LargestRegionStretch(const Scene& scene) {
  double worst = 0.0, worst_time = 0.0;
  const int dim = scene.dim;
  constexpr int kSamples = 1000;
  for (int k = 0; k <= kSamples; ++k) {
    const double t = scene.duration * k / kSamples;
    Mat3 A_bar;
    try {
      A_bar = EvaluateMotion(scene.controller.motion, t).A_bar;
    } catch (const SingularTransformError&) {
      continue;  // refused at load; nothing to bound here
    }
    const Mat3 gram = A_bar.transpose() * A_bar;
    const double stretch = dim == 2
                               ? Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(
                                     gram.topLeftCorner<2, 2>(), Eigen::EigenvaluesOnly)
                                     .eigenvalues()
                                     .maxCoeff()
                               : Eigen::SelfAdjointEigenSolver<Mat3>(gram, Eigen::EigenvaluesOnly)
                                     .eigenvalues()
                                     .maxCoeff();
    if (stretch > worst) {
      worst = stretch;
      worst_time = t;
    }
  }
  return {worst, worst_time};
}

/// The obstacle barrier's sampled-data stiffness M_hat |eig(Abar^T J Abar)| dt / M at the
/// robots' start positions (RegionBarrierStiffnessRatio, docs/obstacles.md section 4): with the
/// region's frame at t = 0, and bounded over the run by sigma_max(Abar(t))^2 |eig(J)| sampled
/// over the duration. A warning when either exceeds 1 for some robot.
std::optional<std::string> ObstacleStiffnessWarning(const Scene& scene,
                                                    const ControllerData& data) {
  const ObstacleField& field = scene.controller.obstacles;
  if (field.empty()) return std::nullopt;
  const int n = std::min(scene.n_robots(), static_cast<int>(data.obstacles.clearance.size()));
  const Mat3 identity = Mat3::Identity();
  double worst = 0.0, worst_bound = 0.0, stretch = 0.0, stretch_time = 0.0;
  int worst_robot = -1, bound_robot = -1;
  double worst_clearance = 0.0, bound_clearance = 0.0, worst_unstretched = 0.0;
  bool stretch_known = false;
  for (int i = 0; i < n; ++i) {
    const double c = data.obstacles.clearance[i];
    if (!std::isfinite(c) || c >= field.gains.R) continue;
    const double m_hat = scene.controller.gains[i].theta_hat0.x(), mass = scene.robots[i].mass;
    const Mat3 J =
        ObstacleVelocityFeedback(field, data.obstacles.broadphase, i, scene.robots[i].position);
    const double ratio =
        c <= field.gains.r
            ? std::numeric_limits<double>::infinity()
            : RegionBarrierStiffnessRatio(J, data.frame.A_bar, scene.dim, m_hat, mass, scene.dt);
    if (ratio > worst) {
      worst = ratio;
      worst_robot = i;
      worst_clearance = c;
      worst_unstretched =
          RegionBarrierStiffnessRatio(J, identity, scene.dim, m_hat, mass, scene.dt);
    }
    if (!stretch_known) {
      std::tie(stretch, stretch_time) = LargestRegionStretch(scene);
      stretch_known = true;
    }
    const double bound =
        stretch * RegionBarrierStiffnessRatio(J, identity, scene.dim, m_hat, mass, scene.dt);
    if (bound > worst_bound) {
      worst_bound = bound;
      bound_robot = i;
      bound_clearance = c;
    }
  }
  if (worst > 1.0)
    return fmt::format(
        "robot {}: obstacle barrier stiffness M_hat |eig(Abar^T J Abar)| dt / M = {:.3g} at its "
        "start clearance {:.3g} m (M_hat U''(c) |Abar^T grad d|^2 dt / M for one face; {:.3g} "
        "without the region's stretch); the sampled loop is only stable below about 2, so a "
        "robot this deep in the barrier can be flung (reduce controller.obstacle.k or dt, or "
        "start farther from the obstacles)",
        worst_robot, worst, worst_clearance, worst_unstretched);
  if (worst_bound > 1.0)
    return fmt::format(
        "robot {}: obstacle barrier stiffness M_hat |eig(Abar^T J Abar)| dt / M at its start "
        "clearance {:.3g} m can reach {:.3g} when the region stretches to sigma_max(Abar)^2 = "
        "{:.3g} (at t = {:.3g} s) across a face normal to its most stretched direction; the "
        "sampled loop is only stable below about 2 (reduce "
        "controller.obstacle.k or dt, or start farther from the obstacles)",
        bound_robot, bound_clearance, worst_bound, stretch, stretch_time);
  return std::nullopt;
}

}  // namespace

std::vector<std::string> SceneWarnings(const Scene& scene) {
  std::vector<std::string> warnings;
  const int n = scene.n_robots();
  std::vector<Vec3> x(n), v(n);
  for (int i = 0; i < n; ++i) {
    x[i] = scene.robots[i].position;
    v[i] = scene.robots[i].velocity;
  }
  ControllerData data = MakeControllerData(scene.controller);
  ComputeTrackingTerms(scene.controller, 0.0, x, v, data);
  double worst_step = 0.0, worst_ratio = 0.0;
  int worst_robot = 0, worst_ratio_robot = 0;
  for (int i = 0; i < n; ++i) {
    const RobotGains& g = scene.controller.gains[i];
    // with s = 0 the T-space velocity is -dzeta: its step against the barrier band
    const double step = data.dzeta[i].norm() * scene.dt / (g.R - g.r);
    if (step > worst_step) {
      worst_step = step;
      worst_robot = i;
    }
    const auto Y = Regressor(scene.controller, data, i);
    const double ratio = g.k_theta * Y.squaredNorm() * scene.dt * scene.dt / scene.robots[i].mass;
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst_ratio_robot = i;
    }
  }
  if (worst_step > 0.05)
    warnings.push_back(fmt::format(
        "robot {}: initial reference speed in T space times dt is {:.1f}% of the barrier band "
        "R - r; above a few percent a robot can jump the collision potential in one step "
        "(reduce dt or k_g/alpha, or start closer to the region)",
        worst_robot, 100.0 * worst_step));
  if (worst_ratio > 1.0)
    warnings.push_back(fmt::format(
        "robot {}: initial adaptation step ratio k_theta |Y|^2 dt^2 / M = {:.3g}; the discrete "
        "adaptive law is stable below about 4 (reduce k_theta or dt)",
        worst_ratio_robot, worst_ratio));
  // the obstacle barrier's sampled-data stiffness at the start (docs/obstacles.md section 4)
  if (std::optional<std::string> w = ObstacleStiffnessWarning(scene, data)) warnings.push_back(*w);
  WarnOfTunnelling(scene, warnings);
  WarnOfSaturationWithoutLimit(scene, warnings);
  return warnings;
}

std::string DescribeScene(const Scene& s) {
  const RobotGains& g = s.controller.gains.front();
  double m_lo = 1e300, m_hi = 0, e_lo = 1e300, e_hi = 0;
  for (const RobotSpec& r : s.robots) {
    m_lo = std::min(m_lo, r.mass);
    m_hi = std::max(m_hi, r.mass);
    e_lo = std::min(e_lo, r.damping);
    e_hi = std::max(e_hi, r.damping);
  }
  std::string text =
      fmt::format("scene {} ({}): {}D, {} robots, {} s at dt = {} s ({} steps), seed {}\n", s.name,
                  s.source, s.dim, s.n_robots(), s.duration, s.dt, s.steps(), s.seed);
  text += fmt::format("  true mass {:.3g}..{:.3g} kg, damping {:.3g}..{:.3g} N s/m, radius {} m\n",
                      m_lo, m_hi, e_lo, e_hi, s.robots.front().radius);
  text += fmt::format("  region: {} row(s); origin x(t) = {}, rotation(t) = {}\n",
                      s.controller.region.rows.size(), s.controller.motion.origin[0].Describe(),
                      s.controller.motion.rotation_angle.Describe());
  text += fmt::format(
      "  controller {}: k_g {} alpha {} k_p {} R {} r {} k_s {} k_beta {} k_delta {} k_theta {}\n",
      ControllerName(s.controller.kind), g.k_g, g.alpha, g.k_p, g.R, g.r, g.k_s, g.k_beta,
      g.k_delta, g.k_theta);
  // actuator limits and smooth potentials (docs/saturation.md, docs/smooth_potentials.md)
  const ControllerModel& c = s.controller;
  double f_lo = std::numeric_limits<double>::infinity(), f_hi = 0.0;
  for (const RobotGains& robot : c.gains) {
    f_lo = std::min(f_lo, robot.max_force);
    f_hi = std::max(f_hi, robot.max_force);
  }
  if (std::isfinite(f_lo))
    text += fmt::format("  actuator limit max_force {:.4g}..{:.4g} N, saturation {}\n", f_lo, f_hi,
                        SaturationModeName(c.saturation));
  if (c.collision_potential != CollisionPotentialKind::kPaper ||
      c.region_smoothing != RegionSmoothing::kPaper)
    text += fmt::format("  potentials: collision {}, region smoothing {} (width {})\n",
                        CollisionPotentialName(c.collision_potential),
                        RegionSmoothingName(c.region_smoothing), c.region_smoothing_width);
  if (c.obstacles.gains.potential != ObstaclePotentialKind::kPaper)
    text += fmt::format("  obstacle potential {} (distance smoothing width {} m)\n",
                        ObstaclePotentialName(c.obstacles.gains.potential),
                        c.obstacles.gains.smoothing_width);
  text += fmt::format("  disturbance {} with bound {} N; inside tolerance {} m\n",
                      DisturbanceName(s.disturbance.kind), s.disturbance.bound, s.inside_tolerance);
  return text;
}

}  // namespace rt
