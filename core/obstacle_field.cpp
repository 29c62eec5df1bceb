#include "core/obstacle_field.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace rt {

std::string ObstaclePotentialName(ObstaclePotentialKind kind) {
  return kind == ObstaclePotentialKind::kSmooth ? "smooth" : "paper";
}

ObstaclePotentialKind ParseObstaclePotential(const std::string& name) {
  if (name == "paper") return ObstaclePotentialKind::kPaper;
  if (name == "smooth") return ObstaclePotentialKind::kSmooth;
  throw std::invalid_argument("unknown obstacle potential '" + name + "' (paper or smooth)");
}

BarrierSample ObstacleBarrier(const ObstacleGains& gains, double clearance) {
  BarrierSample b;
  if (clearance >= gains.R) return b;
  if (clearance <= gains.r) {
    b.potential = std::numeric_limits<double>::infinity();
    return b;
  }
  if (gains.potential == ObstaclePotentialKind::kSmooth) {
    // U = k W^3 / (Delta D^2), W = R^2 - q, D = q - r^2, Delta = R^2 - r^2, q = c^2:
    // dU/dq = -k W^2 (3D + 2W) / (Delta D^3), d2U/dq2 = 6 k Delta W / D^4
    const double q = clearance * clearance;
    const double delta = gains.R * gains.R - gains.r * gains.r;
    const double W = gains.R * gains.R - q, D = q - gains.r * gains.r;
    const double dU_dq = -gains.k * W * W * (3.0 * D + 2.0 * W) / (delta * D * D * D);
    const double d2U_dq2 = 6.0 * gains.k * delta * W / (D * D * D * D);
    b.potential = gains.k * W * W * W / (delta * D * D);
    b.slope = 2.0 * clearance * dU_dq;
    b.curvature = 2.0 * dU_dq + 4.0 * q * d2U_dq2;
    return b;
  }
  // U = k w^2 with w = (q - R^2) / (q - r^2), q = c^2
  const double q = clearance * clearance;
  const double R2 = gains.R * gains.R, r2 = gains.r * gains.r;
  const double den = q - r2;
  const double w = (q - R2) / den;
  const double dw_dq = (R2 - r2) / (den * den);
  const double d2w_dq2 = -2.0 * (R2 - r2) / (den * den * den);
  const double dU_dq = 2.0 * gains.k * w * dw_dq;
  const double d2U_dq2 = 2.0 * gains.k * (dw_dq * dw_dq + w * d2w_dq2);
  b.potential = gains.k * w * w;
  b.slope = 2.0 * clearance * dU_dq;              // dq/dc = 2c
  b.curvature = 2.0 * dU_dq + 4.0 * q * d2U_dq2;  // d/dc (2c dU/dq)
  return b;
}

double BarrierStiffnessRatio(const ObstacleGains& gains, double clearance, double mass_estimate,
                             double mass, double dt) {
  if (clearance <= gains.r) return std::numeric_limits<double>::infinity();
  return mass_estimate * std::abs(ObstacleBarrier(gains, clearance).curvature) * dt / mass;
}

void ValidateObstacleField(const ObstacleField& field, int dim, int n_robots) {
  const ObstacleGains& g = field.gains;
  auto positive = [](double value, const char* what) {
    if (!(value > 0.0) || !std::isfinite(value))
      throw std::invalid_argument(std::string("obstacle ") + what + " must be positive and finite");
  };
  positive(g.k, "gain k");
  positive(g.r, "safe clearance r");
  positive(g.R, "sensing clearance R");
  if (!(g.r < g.R)) throw std::invalid_argument("obstacle r must be smaller than R");
  if (g.potential == ObstaclePotentialKind::kSmooth) positive(g.smoothing_width, "smoothing width");
  for (size_t k = 0; k < field.obstacles.size(); ++k) {
    const Obstacle& o = field.obstacles[k];
    const std::string which = "obstacle " + std::to_string(k) + ": ";
    if (o.dim != dim) throw std::invalid_argument(which + "dim must equal the scene's dim");
    try {
      ValidateObstacle(o);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(which + e.what());
    }
  }
  if (!field.obstacles.empty() && static_cast<int>(field.robot_radius.size()) != n_robots)
    throw std::invalid_argument("obstacles: one robot radius per robot is needed");
  for (double rho : field.robot_radius)
    if (!(rho >= 0.0) || !std::isfinite(rho))
      throw std::invalid_argument("obstacles: robot radius must be >= 0 and finite");
}

// ---- broadphase ----

namespace {
constexpr int64_t kCellBias = int64_t{1} << 20;
int64_t CellCoordinate(double value, double cell) {
  const double c = std::floor(value / cell);
  return static_cast<int64_t>(std::clamp(c, -double(kCellBias - 1), double(kCellBias - 1)));
}
}  // namespace

uint64_t ObstacleBroadphase::Key(const Vec3& x) const {
  uint64_t key = 0;
  for (int k = 0; k < 3; ++k) {
    const int64_t c = k < dim_ ? CellCoordinate(x[k], cell_) : 0;
    key |= static_cast<uint64_t>(c + kCellBias) << (21 * k);
  }
  return key;
}

void ObstacleBroadphase::Build(const ObstacleField& field, double t, int dim) {
  const size_t n = field.obstacles.size();
  bool moving = false;
  for (const Obstacle& o : field.obstacles) moving = moving || !o.motion.IsStatic();
  if (!moving && built_static_ && poses_.size() == n) return;
  dim_ = dim;
  double max_radius = 0.0;
  for (double rho : field.robot_radius) max_radius = std::max(max_radius, rho);
  double reach = field.gains.R + max_radius;
  // the smooth distance falls short of the exact one by at most its error bound
  if (const double width = field.gains.DistanceSmoothing(); width > 0.0) {
    double error = 0.0;
    for (const Obstacle& o : field.obstacles)
      error = std::max(error, SmoothDistanceErrorBound(o, width));
    reach += error;
  }

  // placed obstacles and their inflated bounds
  poses_.resize(n);
  lo_.resize(n);
  hi_.resize(n);
  double max_extent = 0.0;
  for (size_t k = 0; k < n; ++k) {
    poses_[k] = EvaluateObstaclePose(field.obstacles[k], t);
    ObstacleBounds(field.obstacles[k], poses_[k], lo_[k], hi_[k]);
    for (int a = 0; a < dim; ++a) {
      lo_[k][a] -= reach;
      hi_[k][a] += reach;
      max_extent = std::max(max_extent, hi_[k][a] - lo_[k][a]);
    }
  }
  // cells of twice the reach, coarser when an obstacle would span more than 32 cells a side
  cell_ = std::max(2.0 * reach, max_extent / 32.0);

  // register every obstacle in every cell its inflated bounds touch
  entries_.clear();
  for (size_t k = 0; k < n; ++k) {
    int64_t c_lo[3] = {0, 0, 0}, c_hi[3] = {0, 0, 0};
    for (int a = 0; a < dim; ++a) {
      c_lo[a] = CellCoordinate(lo_[k][a], cell_);
      c_hi[a] = CellCoordinate(hi_[k][a], cell_);
    }
    for (int64_t i = c_lo[0]; i <= c_hi[0]; ++i)
      for (int64_t j = c_lo[1]; j <= c_hi[1]; ++j)
        for (int64_t l = c_lo[2]; l <= c_hi[2]; ++l) {
          const uint64_t key = static_cast<uint64_t>(i + kCellBias) |
                               static_cast<uint64_t>(j + kCellBias) << 21 |
                               static_cast<uint64_t>(l + kCellBias) << 42;
          entries_.emplace_back(key, static_cast<int>(k));
        }
  }
  std::sort(entries_.begin(), entries_.end());
  keys_.clear();
  offsets_.clear();
  cells_.clear();
  for (const auto& [key, k] : entries_) {
    if (keys_.empty() || keys_.back() != key) {
      keys_.push_back(key);
      offsets_.push_back(static_cast<int>(cells_.size()));
    }
    cells_.push_back(k);
  }
  offsets_.push_back(static_cast<int>(cells_.size()));
  built_static_ = !moving;
}

std::span<const int> ObstacleBroadphase::Candidates(const Vec3& x) const {
  if (keys_.empty()) return {};
  const uint64_t key = Key(x);
  const auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
  if (it == keys_.end() || *it != key) return {};
  const size_t row = static_cast<size_t>(it - keys_.begin());
  return {cells_.data() + offsets_[row], static_cast<size_t>(offsets_[row + 1] - offsets_[row])};
}

bool ObstacleBroadphase::Near(int k, const Vec3& x) const {
  for (int a = 0; a < dim_; ++a)
    if (x[a] < lo_[k][a] || x[a] > hi_[k][a]) return false;
  return true;
}

// ---- per-robot terms ----

ObstacleRobotTerms EvaluateObstacleTerms(const ObstacleField& field,
                                         const ObstacleBroadphase& broadphase, int i, const Vec3& x,
                                         const Vec3& v) {
  ObstacleRobotTerms terms;
  terms.min_clearance = std::numeric_limits<double>::infinity();
  const double rho = field.robot_radius[i];
  const ObstacleGains& gains = field.gains;
  for (const int k : broadphase.Candidates(x)) {
    if (!broadphase.Near(k, x)) continue;
    const ObstacleDistance d =
        DistanceToObstacle(field.obstacles[k], broadphase.Pose(k), x, gains.DistanceSmoothing());
    const double c = d.distance - rho;
    if (c < terms.min_clearance) {
      terms.min_clearance = c;
      terms.nearest = k;
    }
    if (c >= gains.R) continue;
    if (c <= gains.r) {  // outside the barrier's domain: a safety violation, never integrated
      terms.too_close = true;
      continue;
    }
    const BarrierSample b = ObstacleBarrier(gains, c);
    const double c_dot = d.gradient.dot(v) + d.distance_rate;
    const Vec3 gradient_dot = d.hessian * v + d.gradient_rate;
    terms.potential += b.potential;
    terms.force += b.slope * d.gradient;
    terms.force_rate += (b.curvature * c_dot) * d.gradient + b.slope * gradient_dot;
  }
  return terms;
}

Mat3 BarrierVelocityFeedback(const ObstacleGains& gains, double clearance,
                             const ObstacleDistance& distance) {
  if (clearance >= gains.R || clearance <= gains.r) return Mat3::Zero();
  const BarrierSample b = ObstacleBarrier(gains, clearance);
  return b.curvature * distance.gradient * distance.gradient.transpose() +
         b.slope * distance.hessian;
}

double RegionBarrierStiffnessRatio(const Mat3& feedback, const Mat3& A_bar, int dim,
                                   double mass_estimate, double mass, double dt) {
  if (!feedback.allFinite()) return std::numeric_limits<double>::infinity();
  const Mat3 m = A_bar.transpose() * feedback * A_bar;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig2(m.topLeftCorner<2, 2>(),
                                                            Eigen::EigenvaluesOnly);
  const double radius = dim == 2 ? eig2.eigenvalues().cwiseAbs().maxCoeff()
                                 : Eigen::SelfAdjointEigenSolver<Mat3>(m, Eigen::EigenvaluesOnly)
                                       .eigenvalues()
                                       .cwiseAbs()
                                       .maxCoeff();
  return mass_estimate * radius * dt / mass;
}

Mat3 ObstacleVelocityFeedback(const ObstacleField& field, const ObstacleBroadphase& broadphase,
                              int i, const Vec3& x) {
  Mat3 feedback = Mat3::Zero();
  const double rho = field.robot_radius[i];
  for (const int k : broadphase.Candidates(x)) {
    if (!broadphase.Near(k, x)) continue;
    const ObstacleDistance d = DistanceToObstacle(field.obstacles[k], broadphase.Pose(k), x,
                                                  field.gains.DistanceSmoothing());
    feedback += BarrierVelocityFeedback(field.gains, d.distance - rho, d);
  }
  return feedback;
}

void ObstacleData::Resize(int n) {
  potential.assign(n, 0.0);
  clearance.assign(n, std::numeric_limits<double>::infinity());
  nearest.assign(n, -1);
  too_close.assign(n, 0);
  min_clearance = std::numeric_limits<double>::infinity();
  min_robot = min_obstacle = -1;
  violated = false;
}

void ObstacleData::Reduce() {
  min_clearance = std::numeric_limits<double>::infinity();
  min_robot = min_obstacle = -1;
  violated = false;
  for (size_t i = 0; i < clearance.size(); ++i) {
    violated = violated || too_close[i];
    if (clearance[i] < min_clearance) {
      min_clearance = clearance[i];
      min_robot = static_cast<int>(i);
      min_obstacle = nearest[i];
    }
  }
}

}  // namespace rt
