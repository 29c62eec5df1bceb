#pragma once
/// The obstacles a controller avoids: a world-space barrier potential per robot and obstacle,
/// its gradient and exact time derivative, and a broadphase so that each robot only meets the
/// obstacles near it (docs/obstacles.md).
///
/// Symbols (per robot i and obstacle o; rho_i is the robot's radius):
///   c_io = d_o(x_i, t) - rho_i                 clearance, m
///   U(c) = k_o ((c^2 - R_o^2) / (c^2 - r_o^2))^2 on r_o < c < R_o, 0 beyond R_o
///                                              (the pair potential's family, in c)
///   grad_x U_io = U'(c) grad_x d_o            world force, N-like (gain units)
///   d/dt grad_x U_io = U''(c) cdot grad_x d_o + U'(c) (Hess_x d_o xdot_i + partial_t grad_x d_o)
///   cdot = grad_x d_o . xdot_i + partial_t d_o
/// In the controller the world gradient enters the tracking index through T = A (x - x_o):
///   dzeta_i += Abar^T sum_o grad_x U_io       (d/dT = A^-T d/dx)
///   dzeta_dot_i += Abardot^T sum_o grad_x U_io + Abar^T sum_o d/dt grad_x U_io
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/obstacle.h"
#include "core/types.h"

namespace rt {

/// The obstacle barrier's form (docs/obstacles.md section 2a).
enum class ObstaclePotentialKind {
  kPaper,   ///< U = k w^2 on the exact distance: C1 at R_o, Hessian jumps at feature changes
  kSmooth,  ///< U = k (R^2 - c^2)^3 / ((R^2 - r^2)(c^2 - r^2)^2) on SmoothShapeDistance: C2
};

/// "paper" or "smooth".
std::string ObstaclePotentialName(ObstaclePotentialKind kind);
/// Parses an obstacle potential name; throws std::invalid_argument on anything else.
ObstaclePotentialKind ParseObstaclePotential(const std::string& name);

/// Gains of the obstacle barrier (world clearances, m).
struct ObstacleGains {
  double k = 0.5;   ///< barrier gain k_o > 0
  double R = 0.6;   ///< sensing clearance R_o > r_o, m
  double r = 0.25;  ///< safe clearance r_o > 0, m
  ObstaclePotentialKind potential = ObstaclePotentialKind::kPaper;
  double smoothing_width = 0.05;  ///< w of SmoothShapeDistance (smooth only), m
  /// The distance smoothing width in use: smoothing_width when smooth, else 0 (exact).
  double DistanceSmoothing() const {
    return potential == ObstaclePotentialKind::kSmooth ? smoothing_width : 0.0;
  }
};

/// U(c), U'(c) and U''(c) of the barrier at clearance c (m).
struct BarrierSample {
  double potential = 0.0;
  double slope = 0.0;      ///< dU/dc
  double curvature = 0.0;  ///< d^2U/dc^2
};

/// The barrier at clearance c: zero for c >= R; +infinity potential for c <= r. The paper's
/// form or the smooth one (gains.potential).
BarrierSample ObstacleBarrier(const ObstacleGains& gains, double clearance);

/// Sampled-data stiffness of the barrier at clearance c (m), docs/obstacles.md section 4:
/// M_hat U''(c) dt / M, the loop gain of the Hessian term's velocity feedback (through xddot_r
/// and Y theta_hat) held over one step of dt (s), with the mass estimate M_hat and the true mass
/// M (kg). The loop is only stable below about 2: above it a robot can be flung instead of
/// held. 0 beyond R; +infinity at or below r.
double BarrierStiffnessRatio(const ObstacleGains& gains, double clearance, double mass_estimate,
                             double mass, double dt);

/// The obstacles of a scene as the controller sees them.
struct ObstacleField {
  std::vector<Obstacle> obstacles;
  ObstacleGains gains;
  std::vector<double> robot_radius;  ///< rho_i per robot, m (the clearance is d - rho_i)
  bool empty() const { return obstacles.empty(); }
};

/// Throws std::invalid_argument naming the rule broken (gains, an obstacle (by index), dim,
/// one radius per robot).
void ValidateObstacleField(const ObstacleField& field, int dim, int n_robots);

/// Uniform grid over the obstacles' world bounds inflated by the reach R_o + max rho_i: a robot
/// only meets the obstacles registered in its own cell. Rebuilt when an obstacle moves.
class ObstacleBroadphase {
 public:
  /// Places the obstacles at time t (s) and fills the grid (once for static obstacles).
  void Build(const ObstacleField& field, double t, int dim);
  /// Obstacles whose inflated bounds may contain x (ascending index).
  std::span<const int> Candidates(const Vec3& x) const;
  /// True when x is inside obstacle k's inflated bounds.
  bool Near(int k, const Vec3& x) const;
  const ObstaclePose& Pose(int k) const { return poses_[k]; }
  const std::vector<ObstaclePose>& Poses() const { return poses_; }
  double cell_size() const { return cell_; }

 private:
  uint64_t Key(const Vec3& x) const;
  int dim_ = 2;
  bool built_static_ = false;
  double cell_ = 1.0;
  std::vector<ObstaclePose> poses_;
  std::vector<Vec3> lo_, hi_;                      // inflated world bounds
  std::vector<std::pair<uint64_t, int>> entries_;  // (cell key, obstacle), sorted
  std::vector<uint64_t> keys_;                     // cell key of each run in cells_
  std::vector<int> offsets_, cells_;               // obstacles per key, compressed rows
};

/// The obstacle barrier's velocity feedback in the reference acceleration, docs/obstacles.md
/// section 4: the world force's rate is Fdot_i = J_i xdot_i + (terms of the obstacles' motion)
/// with the symmetric J_i = sum_o U''(c_io) g_io g_io^T + U'(c_io) Hess_x d_io (g = grad_x d),
/// and xddot_r carries -Abar Abar^T J_i xdot_i.
Mat3 BarrierVelocityFeedback(const ObstacleGains& gains, double clearance,
                             const ObstacleDistance& distance);

/// Sampled-data stiffness of that feedback in the region's frame: M_hat dt / M times the
/// spectral radius of Abar^T J Abar (the eigenvalues of Abar Abar^T J), which for one face is
/// M_hat U''(c) |Abar^T grad_x d|^2 dt / M. With Abar = I and one obstacle's face it is
/// BarrierStiffnessRatio. +infinity when J is not finite.
double RegionBarrierStiffnessRatio(const Mat3& feedback, const Mat3& A_bar, int dim,
                                   double mass_estimate, double mass, double dt);

/// J_i of robot i at x (m) (BarrierVelocityFeedback summed over the obstacles within R_o),
/// obstacles placed by `broadphase`. Terms at or below r_o are left out, as in
/// EvaluateObstacleTerms.
Mat3 ObstacleVelocityFeedback(const ObstacleField& field, const ObstacleBroadphase& broadphase,
                              int i, const Vec3& x);

/// One robot's obstacle terms: potential, world gradient and its total time derivative.
struct ObstacleRobotTerms {
  double potential = 0.0;          ///< sum_o U_io
  Vec3 force = Vec3::Zero();       ///< sum_o grad_x U_io
  Vec3 force_rate = Vec3::Zero();  ///< d/dt of force along (x_i, xdot_i) and the motions
  double min_clearance = 0.0;      ///< smallest c_io among candidates (+inf if none)
  int nearest = -1;                ///< that obstacle
  bool too_close = false;          ///< some c_io <= r_o (that term is skipped)
};

/// Terms of robot i at position x (m) and velocity v (m/s), obstacles placed by `broadphase`.
ObstacleRobotTerms EvaluateObstacleTerms(const ObstacleField& field,
                                         const ObstacleBroadphase& broadphase, int i, const Vec3& x,
                                         const Vec3& v);

/// Per-step obstacle state of the controller.
struct ObstacleData {
  ObstacleBroadphase broadphase;
  std::vector<double> potential;   ///< sum_o U_io per robot
  std::vector<double> clearance;   ///< smallest sensed clearance per robot, m (+inf if none)
  std::vector<int> nearest;        ///< its obstacle, -1 if none
  std::vector<uint8_t> too_close;  ///< 1 if robot i is within r_o of some obstacle
  double min_clearance = 0.0;      ///< smallest sensed clearance over robots, m (+inf)
  int min_robot = -1, min_obstacle = -1;
  bool violated = false;  ///< some robot within r_o of an obstacle: stop the run
  void Resize(int n);
  /// Serial reduction of the per-robot entries, in index order.
  void Reduce();
};

}  // namespace rt
