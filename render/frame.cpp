#include "render/frame.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "core/triangle_mesh.h"
#include "render/font.h"

namespace rt {
namespace {

/// Height in px of the bands kept free above (HUD) and below (scale bar, legend) the scene.
double BandHeight(int width, int height) {
  const int scale = TextScale(width, height);
  return (kGlyphHeight + 14) * scale + 0.02 * height;
}

/// Fraction of the box's projected extent over the usable part of the image (<= 1 fits).
double ProjectedFill(const Camera& camera, const Vec3& min, const Vec3& max, int width,
                     int height) {
  const double band = BandHeight(width, height);
  const double half_w = 0.5 * width * 0.92;
  const double half_h = 0.5 * height - band;
  double worst = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 p((corner & 1) ? max.x() : min.x(), (corner & 2) ? max.y() : min.y(),
                 (corner & 4) ? max.z() : min.z());
    const PixelPoint q = WorldToPixel(camera, width, height, p);
    if (!q.in_front || q.depth <= 0.0) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, std::abs(q.x - 0.5 * width) / half_w);
    worst = std::max(worst, std::abs(q.y - 0.5 * height) / half_h);
  }
  return worst;
}

}  // namespace

Rgba RobotColour(FrameRobot::State state) {
  switch (state) {
    case FrameRobot::State::kInside:
      return palette::kRobotInside;
    case FrameRobot::State::kOutside:
      return palette::kRobotOutside;
    case FrameRobot::State::kTooClose:
      return palette::kRobotTooClose;
  }
  return palette::kRobotInside;
}

void ValidateFrame(const FrameDescription& frame) {
  if (frame.dim != 2 && frame.dim != 3) throw std::invalid_argument("frame: dim must be 2 or 3");
  if (frame.width <= 0 || frame.height <= 0)
    throw std::invalid_argument("frame: width and height must be positive");
  if (frame.camera.dim != frame.dim)
    throw std::invalid_argument("frame: camera.dim must equal the frame's dim");
  if (frame.dim == 2 && !(frame.camera.metres_per_pixel > 0.0))
    throw std::invalid_argument("frame: camera.metres_per_pixel must be positive");
  if (frame.dim == 3 && (frame.camera.eye - frame.camera.target).norm() <= 0.0)
    throw std::invalid_argument("frame: camera eye and target must differ");
  if (!frame.region.rows.empty()) {
    if (frame.region.dim != frame.dim)
      throw std::invalid_argument("frame: region.dim must equal the frame's dim");
    if (static_cast<int>(frame.region.rows.size()) > kMaxRenderRows)
      throw std::invalid_argument("frame: the renderer draws at most " +
                                  std::to_string(kMaxRenderRows) + " region rows, got " +
                                  std::to_string(frame.region.rows.size()));
    ValidateRegion(frame.region);
  }
  for (size_t i = 0; i < frame.robots.size(); ++i) {
    const FrameRobot& robot = frame.robots[i];
    if (!robot.position.allFinite() || !(robot.radius > 0.0) || !std::isfinite(robot.radius))
      throw std::invalid_argument("frame: robot " + std::to_string(i) +
                                  " needs a finite position and a positive radius");
  }
  for (size_t k = 0; k < frame.obstacles.size(); ++k) {
    const FrameObstacle& o = frame.obstacles[k];
    const bool placed = o.origin.allFinite() && o.rotation.allFinite();
    const bool mesh_ok = o.shape != ObstacleShape::kMesh || (o.mesh && frame.dim == 3);
    const bool flat_ok =
        o.shape != ObstacleShape::kPolygon || (o.vertices.size() >= 3 && frame.dim == 2);
    if (!placed || !mesh_ok || !flat_ok)
      throw std::invalid_argument("frame: obstacle " + std::to_string(k) +
                                  " needs a finite placement (a mesh its triangles, in 3D; a "
                                  "polygon 3 vertices, in 2D)");
  }
}

FrameObstacle PlaceObstacle(const Obstacle& obstacle, double t) {
  FrameObstacle out;
  out.shape = obstacle.shape;
  out.center = obstacle.center;
  out.radius = obstacle.radius;
  out.half_extents = obstacle.half_extents;
  out.orientation = obstacle.orientation;
  out.from = obstacle.from;
  out.to = obstacle.to;
  out.vertices = obstacle.vertices;
  if (obstacle.mesh && obstacle.mesh->Triangles())  // aliasing: shares the query's ownership
    out.mesh = std::shared_ptr<const TriangleMesh>(obstacle.mesh, obstacle.mesh->Triangles());
  const ObstaclePose pose = EvaluateObstaclePose(obstacle, t);
  out.rotation = pose.rotation;
  out.origin = pose.origin;
  return out;
}

std::vector<Vec3> ObstacleOutline2D(const FrameObstacle& o, int segments) {
  std::vector<Vec3> local;
  const int n = std::max(segments, 8);
  const double turn = 2.0 * std::numbers::pi;
  switch (o.shape) {
    case ObstacleShape::kSphere:
      for (int k = 0; k < n; ++k)
        local.push_back(o.center +
                        o.radius * Vec3(std::cos(turn * k / n), std::sin(turn * k / n), 0.0));
      break;
    case ObstacleShape::kBox: {
      const Vec3 ax = o.orientation.col(0) * o.half_extents.x();
      const Vec3 ay = o.orientation.col(1) * o.half_extents.y();
      const double sign = o.orientation.determinant() >= 0.0 ? 1.0 : -1.0;  // keep it CCW
      for (const auto& [u, v] : {std::pair{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}})
        local.push_back(o.center + u * ax + sign * v * ay);
      break;
    }
    case ObstacleShape::kCapsule: {
      // a stadium: half a circle round `to`, then half round `from`, counter-clockwise
      Vec3 axis = o.to - o.from;
      axis.z() = 0.0;
      const double start = std::atan2(axis.y(), axis.x()) - 0.5 * std::numbers::pi;
      const int half = n / 2;
      for (int k = 0; k <= half; ++k) {
        const double a = start + std::numbers::pi * k / half;
        local.push_back(o.to + o.radius * Vec3(std::cos(a), std::sin(a), 0.0));
      }
      for (int k = 0; k <= half; ++k) {
        const double a = start + std::numbers::pi + std::numbers::pi * k / half;
        local.push_back(o.from + o.radius * Vec3(std::cos(a), std::sin(a), 0.0));
      }
      break;
    }
    case ObstacleShape::kPolygon:
      for (const Vec2& v : o.vertices) local.emplace_back(v.x(), v.y(), 0.0);
      break;
    case ObstacleShape::kMesh:
      break;
  }
  std::vector<Vec3> world;
  world.reserve(local.size());
  for (const Vec3& p : local) {
    Vec3 x = o.ToWorld(p);
    x.z() = 0.0;
    world.push_back(x);
  }
  return world;
}

WorldBox ObstacleWorldBox(const Obstacle& obstacle, double t) {
  Vec3 lo, hi;
  ObstacleBounds(obstacle, EvaluateObstaclePose(obstacle, t), lo, hi);
  WorldBox box;
  if (obstacle.dim == 2) lo.z() = hi.z() = 0.0;
  box.Extend(lo);
  box.Extend(hi);
  return box;
}

WorldBox RegionTBox(const Region& region) {
  WorldBox box;
  bool bounded = false;
  Vec3 lo = Vec3::Constant(-std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(std::numeric_limits<double>::infinity());
  for (const RegionRow& row : region.rows) {
    if (row.shape != RowShape::kSuperellipsoid || row.outside) continue;
    bounded = true;
    lo = lo.cwiseMax(row.centre - row.semi_axes);
    hi = hi.cwiseMin(row.centre + row.semi_axes);
  }
  if (!bounded) return box;
  if (region.dim == 2) lo.z() = hi.z() = 0.0;
  if ((lo.array() <= hi.array()).all()) {
    box.min = lo;
    box.max = hi;
  }
  return box;
}

WorldBox RegionWorldBox(const Region& region, const RegionFrame& frame) {
  const WorldBox t_box = RegionTBox(region);
  WorldBox box;
  if (t_box.Empty()) return box;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 t((corner & 1) ? t_box.max.x() : t_box.min.x(),
                 (corner & 2) ? t_box.max.y() : t_box.min.y(),
                 (corner & 4) ? t_box.max.z() : t_box.min.z());
    Vec3 x = frame.A_bar * t + frame.origin;
    ProjectToDim(region.dim, x);
    box.Extend(x);
  }
  return box;
}

Camera FitCamera(int dim, const Vec3& min_in, const Vec3& max_in, int width, int height) {
  if (dim != 2 && dim != 3) throw std::invalid_argument("FitCamera: dim must be 2 or 3");
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("FitCamera: width and height must be positive");
  Vec3 min = min_in, max = max_in;
  if (!min.allFinite() || !max.allFinite() || !(min.array() <= max.array()).all()) {
    min = Vec3::Constant(-1.0);
    max = Vec3::Constant(1.0);
  }
  if (dim == 2) min.z() = max.z() = 0.0;
  // a degenerate box (one robot, all on a line) still gets a sensible view
  const double largest = std::max((max - min).maxCoeff(), 1e-6);
  const double floor_extent = largest < 1e-3 ? 1.0 : 1e-3 * largest;
  for (int k = 0; k < dim; ++k) {
    const double missing = floor_extent - (max[k] - min[k]);
    if (missing > 0.0) {
      min[k] -= 0.5 * missing;
      max[k] += 0.5 * missing;
    }
  }

  Camera camera;
  camera.dim = dim;
  camera.bounds_min = min;
  camera.bounds_max = max;
  const Vec3 centre = 0.5 * (min + max);
  if (dim == 2) {
    const double usable_w = width * 0.92;
    const double usable_h = std::max(1.0, height - 2.0 * BandHeight(width, height));
    camera.centre = centre;
    camera.metres_per_pixel =
        std::max((max.x() - min.x()) / usable_w, (max.y() - min.y()) / usable_h);
    return camera;
  }

  // 3D: look from the front right, 35 deg above the ground, then move in until the box's
  // corners just fill the usable part of the image
  const double azimuth = -60.0 * std::numbers::pi / 180.0;
  const double elevation = 35.0 * std::numbers::pi / 180.0;
  const Vec3 direction(std::cos(elevation) * std::cos(azimuth),
                       std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  const double radius = 0.5 * (max - min).norm();
  camera.target = centre;
  camera.up = Vec3::UnitZ();
  auto place = [&](double distance) {
    camera.eye = camera.target + distance * direction;
    // the ground grid reaches past the box: keep it inside the clip range
    camera.near_clip = std::max(0.01 * distance, distance - 2.5 * radius);
    camera.far_clip = distance + 4.0 * radius;
  };
  // perspective makes the box's image lopsided: a few rounds of moving in, then sliding the
  // view so that the box's image is centred
  Vec3 look_at = centre;
  for (int round = 0; round < 4; ++round) {
    double far_enough = radius / std::sin(0.5 * camera.fov_y);
    for (int grow = 0; grow < 60; ++grow) {
      place(far_enough);
      if (ProjectedFill(camera, min, max, width, height) <= 1.0) break;
      far_enough *= 1.5;
    }
    double near_enough = 0.0;
    for (int iteration = 0; iteration < 40; ++iteration) {
      const double mid = 0.5 * (near_enough + far_enough);
      place(mid);
      if (ProjectedFill(camera, min, max, width, height) <= 1.0)
        far_enough = mid;
      else
        near_enough = mid;
    }
    place(far_enough);
    if (round == 3) break;
    double x_lo = width, x_hi = 0.0, y_lo = height, y_hi = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p((corner & 1) ? max.x() : min.x(), (corner & 2) ? max.y() : min.y(),
                   (corner & 4) ? max.z() : min.z());
      const PixelPoint q = WorldToPixel(camera, width, height, p);
      x_lo = std::min(x_lo, q.x);
      x_hi = std::max(x_hi, q.x);
      y_lo = std::min(y_lo, q.y);
      y_hi = std::max(y_hi, q.y);
    }
    const double distance = (camera.eye - camera.target).norm();
    const double metres_per_px = 2.0 * distance * std::tan(0.5 * camera.fov_y) / height;
    const Vec3 forward = (camera.target - camera.eye).normalized();
    const Vec3 right = forward.cross(camera.up).normalized();
    const Vec3 screen_up = right.cross(forward);
    look_at += metres_per_px *
               (0.5 * (x_lo + x_hi - width) * right - 0.5 * (y_lo + y_hi - height) * screen_up);
    camera.target = look_at;
  }
  return camera;
}

Mat4 ViewMatrix(const Camera& camera) {
  Mat4 view = Mat4::Identity();
  if (camera.dim == 2) return view;
  const Vec3 f = (camera.target - camera.eye).normalized();
  Vec3 s = f.cross(camera.up);
  if (s.norm() < 1e-12) s = f.cross(Vec3::UnitY());  // looking along up: any side vector
  s.normalize();
  const Vec3 u = s.cross(f);
  view.block<1, 3>(0, 0) = s.transpose();
  view.block<1, 3>(1, 0) = u.transpose();
  view.block<1, 3>(2, 0) = -f.transpose();
  view(0, 3) = -s.dot(camera.eye);
  view(1, 3) = -u.dot(camera.eye);
  view(2, 3) = f.dot(camera.eye);
  return view;
}

Mat4 WorldToClip(const Camera& camera, int width, int height) {
  Mat4 m = Mat4::Zero();
  if (camera.dim == 2) {
    const double sx = 2.0 / (camera.metres_per_pixel * width);
    const double sy = 2.0 / (camera.metres_per_pixel * height);
    m(0, 0) = sx;
    m(0, 3) = -sx * camera.centre.x();
    m(1, 1) = sy;
    m(1, 3) = -sy * camera.centre.y();
    m(3, 3) = 1.0;  // z row stays zero: every 2D point has NDC depth 0
    return m;
  }
  const double aspect = static_cast<double>(width) / height;
  const double f = 1.0 / std::tan(0.5 * camera.fov_y);
  const double n = camera.near_clip, fa = camera.far_clip;
  m(0, 0) = f / aspect;
  m(1, 1) = f;
  m(2, 2) = (fa + n) / (n - fa);
  m(2, 3) = 2.0 * fa * n / (n - fa);
  m(3, 2) = -1.0;
  return m * ViewMatrix(camera);
}

PixelPoint WorldToPixel(const Camera& camera, int width, int height, const Vec3& world) {
  return WorldToPixel(WorldToClip(camera, width, height), width, height, world);
}

PixelPoint WorldToPixel(const Mat4& world_to_clip, int width, int height, const Vec3& world) {
  const Eigen::Vector4d clip =
      world_to_clip * Eigen::Vector4d(world.x(), world.y(), world.z(), 1.0);
  PixelPoint out;
  out.in_front = clip.w() > 0.0;
  const double w = std::abs(clip.w()) > 1e-300 ? clip.w() : 1e-300;
  out.x = 0.5 * (clip.x() / w + 1.0) * width;
  out.y = 0.5 * (1.0 - clip.y() / w) * height;
  out.depth = 0.5 * (clip.z() / w + 1.0);
  return out;
}

Vec3 PixelToWorld2D(const Camera& camera, int width, int height, double px, double py) {
  return Vec3(camera.centre.x() + (px - 0.5 * width) * camera.metres_per_pixel,
              camera.centre.y() - (py - 0.5 * height) * camera.metres_per_pixel, 0.0);
}

double NiceLength(double approx) {
  if (!(approx > 0.0) || !std::isfinite(approx)) return 1.0;
  const double base = std::pow(10.0, std::floor(std::log10(approx)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * base <= approx * (1.0 + 1e-9)) return m * base;
  return base;
}

std::string FormatLength(double metres) {
  char text[48];
  if (metres >= 1.0)
    std::snprintf(text, sizeof text, "%g m", metres);
  else if (metres >= 0.01)
    std::snprintf(text, sizeof text, "%g cm", metres * 100.0);
  else
    std::snprintf(text, sizeof text, "%g mm", metres * 1000.0);
  return text;
}

ScaleBar ChooseScaleBar(double metres_per_pixel, int width) {
  ScaleBar bar;
  // the 1-2-5 length nearest (by ratio) to a fifth of the width, at most a third of it
  const double target = 0.2 * width * metres_per_pixel;
  const double below = NiceLength(target);
  const double mantissa = below / std::pow(10.0, std::floor(std::log10(below) + 1e-9));
  const double above = below * (mantissa < 1.5 ? 2.0 : mantissa < 3.0 ? 2.5 : 2.0);
  const bool take_above = above / target < target / below && above <= 1.5 * target;
  bar.length_m = take_above ? above : below;
  bar.length_px = bar.length_m / metres_per_pixel;
  bar.label = FormatLength(bar.length_m);
  return bar;
}

double GroundGridSpacing(const Camera& camera) {
  const Vec3 extent = camera.bounds_max - camera.bounds_min;
  return NiceLength(std::max(std::max(extent.x(), extent.y()), 1e-3) / 8.0);
}

int TextScale(int width, int height) {
  const long by_height = std::lround(height / 360.0);
  const long by_width = std::lround(width / 640.0);
  return static_cast<int>(std::clamp(std::min(by_height, by_width), 1L, 4L));
}

}  // namespace rt
