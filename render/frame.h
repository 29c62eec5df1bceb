#pragma once
/// Stage one of rendering (as MuJoCo's mjvScene): a plain description of what is on screen in
/// one frame. No GL here, so everything in this file is unit-testable; render/rasterizer.h is
/// stage two and turns a FrameDescription into pixels.
///
/// Pixel coordinates used throughout render/: x to the right from the image's left edge, y down
/// from its top edge, in px; pixel (i, j) covers [i, i+1) x [j, j+1) and its centre is
/// (i + 0.5, j + 0.5). A 2D camera looks down the world z axis with world +x to the right and
/// world +y up on screen.
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/obstacle.h"
#include "core/region.h"
#include "core/region_motion.h"
#include "core/types.h"

namespace rt {

using Mat4 = Eigen::Matrix4d;

/// Straight-alpha sRGB colour, components in [0, 1].
struct Rgba {
  float r = 0.0f, g = 0.0f, b = 0.0f, a = 1.0f;
};

/// The fixed palette: Tableau 10 hues (matplotlib's default cycle) on a paper-white background,
/// chosen to read well projected in a talk and printed in a paper.
namespace palette {
inline constexpr Rgba kBackground{0.980f, 0.980f, 0.969f, 1.0f};   ///< #FAFAF7
inline constexpr Rgba kRegionFill{0.122f, 0.467f, 0.706f, 0.16f};  ///< tab:blue, translucent
inline constexpr Rgba kRegionOutline{0.090f, 0.341f, 0.541f, 1.0f};
inline constexpr Rgba kRobotInside{0.173f, 0.627f, 0.173f, 1.0f};    ///< tab:green
inline constexpr Rgba kRobotOutside{1.000f, 0.498f, 0.055f, 1.0f};   ///< tab:orange
inline constexpr Rgba kRobotTooClose{0.839f, 0.153f, 0.157f, 1.0f};  ///< tab:red
inline constexpr Rgba kRobotEdge{0.10f, 0.10f, 0.10f, 0.55f};        ///< disc outline (2D)
inline constexpr Rgba kTrail{0.306f, 0.361f, 0.478f, 0.55f};         ///< newest end; fades to 0
inline constexpr Rgba kCentrePath{0.090f, 0.341f, 0.541f, 0.85f};    ///< dashed
inline constexpr Rgba kScaleBar{0.133f, 0.133f, 0.133f, 1.0f};
inline constexpr Rgba kText{0.118f, 0.118f, 0.118f, 1.0f};
inline constexpr Rgba kPanel{1.0f, 1.0f, 1.0f, 0.82f};        ///< behind HUD, legend, scale bar
inline constexpr Rgba kPanelEdge{0.0f, 0.0f, 0.0f, 0.18f};    ///< 1 px frame of a panel
inline constexpr Rgba kGround{0.945f, 0.945f, 0.929f, 1.0f};  ///< 3D ground plane
inline constexpr Rgba kGridMinor{0.62f, 0.62f, 0.60f, 0.30f};
inline constexpr Rgba kGridMajor{0.50f, 0.50f, 0.48f, 0.40f};
inline constexpr Rgba kShadow{0.0f, 0.0f, 0.0f, 0.22f};  ///< robot shadows on the ground (3D)
inline constexpr Rgba kObstacleFill{0.549f, 0.337f, 0.294f, 1.0f};  ///< tab:brown, opaque
inline constexpr Rgba kObstacleEdge{0.333f, 0.204f, 0.176f, 1.0f};  ///< 2D outline
}  // namespace palette

/// One robot as drawn: a disc (2D) or sphere (3D) of its true radius.
struct FrameRobot {
  enum class State { kInside, kOutside, kTooClose };
  Vec3 position = Vec3::Zero();  ///< world, m
  double radius = 0.1;           ///< m
  State state = State::kInside;
};

/// The palette colour of a robot state.
Rgba RobotColour(FrameRobot::State state);

/// One obstacle as drawn: its shape in its own coordinates p (the fields of core/obstacle.h's
/// Obstacle that its shape uses) and where it is at the frame's time, x = rotation p + origin.
struct FrameObstacle {
  ObstacleShape shape = ObstacleShape::kSphere;
  Vec3 center = Vec3::Zero();                   ///< sphere, box: m
  double radius = 0.0;                          ///< sphere, capsule: m
  Vec3 half_extents = Vec3::Zero();             ///< box: m (z unused in 2D)
  Mat3 orientation = Mat3::Identity();          ///< box: columns are its axes
  Vec3 from = Vec3::Zero(), to = Vec3::Zero();  ///< capsule segment, m
  std::vector<Vec2> vertices;                   ///< polygon, counter-clockwise, m
  std::shared_ptr<const TriangleMesh> mesh;     ///< mesh triangles (shared, not copied)
  Mat3 rotation = Mat3::Identity();             ///< placement at the frame's time
  Vec3 origin = Vec3::Zero();                   ///< m
  Vec3 ToWorld(const Vec3& p) const { return rotation * p + origin; }
};

/// Obstacle `obstacle` where its motion puts it at time t (s).
FrameObstacle PlaceObstacle(const Obstacle& obstacle, double t);

/// The outline of a 2D obstacle at its placement, world m (z = 0), counter-clockwise, not
/// repeating the first point: a disc and a capsule's ends with `segments` points per full turn,
/// a box's four corners, a polygon's vertices. Every 2D outline is convex. Empty for a mesh.
std::vector<Vec3> ObstacleOutline2D(const FrameObstacle& obstacle, int segments = 64);

/// The view. 2D: orthographic, top-down, `centre` at the image centre, `metres_per_pixel`.
/// 3D: perspective from `eye` looking at `target`. FitCamera() fills one in for a whole run.
struct Camera {
  int dim = 2;
  Vec3 centre = Vec3::Zero();      ///< 2D: world point at the image centre, m
  double metres_per_pixel = 0.01;  ///< 2D: m/px
  Vec3 eye{6.0, -8.0, 5.0};        ///< 3D: camera position, m
  Vec3 target = Vec3::Zero();      ///< 3D: point looked at, m
  Vec3 up = Vec3::UnitZ();         ///< 3D: up direction
  double fov_y = 0.698;            ///< 3D: vertical field of view, rad (40 deg)
  double near_clip = 0.1;          ///< 3D: m
  double far_clip = 100.0;         ///< 3D: m
  /// The world box the camera was fitted to; in 3D the ground grid lies at bounds_min.z and
  /// covers this box's xy extent with a margin.
  Vec3 bounds_min = Vec3::Constant(-1.0);
  Vec3 bounds_max = Vec3::Constant(1.0);
};

/// Everything drawn in one frame. Observers build it from the simulation's data; render/ does
/// not know where it comes from.
struct FrameDescription {
  int dim = 2;
  int width = 1280, height = 720;  ///< px; must match the renderer's size
  double time = 0.0;               ///< s
  std::string hud;                 ///< heads-up text ('\n' starts a new line), ASCII
  Region region;                   ///< rows in T space; at most kMaxRenderRows
  RegionFrame region_frame;        ///< T = A (x - origin) at this instant
  std::vector<FrameRobot> robots;
  std::vector<std::vector<Vec3>> trails;  ///< per robot, world m, oldest first (fades out)
  std::vector<Vec3> centre_path;          ///< the region origin's path so far, world m
  std::vector<FrameObstacle> obstacles;   ///< placed at `time`; drawn under the robots
  Camera camera;
  bool legend = true;     ///< draw the robot-state legend (bottom right)
  bool scale_bar = true;  ///< draw the scale bar (2D) or grid spacing (3D), bottom left
};

/// Most region rows the renderer evaluates per pixel (uniform array size in the shader).
inline constexpr int kMaxRenderRows = 16;

/// Throws std::invalid_argument naming the broken rule (dims, size, row count, camera).
void ValidateFrame(const FrameDescription& frame);

/// An axis-aligned world box; empty until extended.
struct WorldBox {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());
  bool Empty() const { return !(min.array() <= max.array()).all(); }
  void Extend(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void Extend(const WorldBox& other) {
    if (other.Empty()) return;
    Extend(other.min);
    Extend(other.max);
  }
};

/// Box in T space holding the region: the intersection of its inside superellipsoid rows'
/// boxes c +- a (a superellipsoid with p >= 2 lies inside that box). Empty when no such row
/// bounds the region (only half-spaces and outside rows).
WorldBox RegionTBox(const Region& region);
/// World box of the region at one instant: RegionTBox mapped through A_bar and origin.
WorldBox RegionWorldBox(const Region& region, const RegionFrame& frame);
/// World box of an obstacle at its placement (core's ObstacleBounds; z = 0 in 2D).
WorldBox ObstacleWorldBox(const Obstacle& obstacle, double t);

/// A camera framing the world box [min, max] (robots and region over the whole run) in a
/// width x height image, leaving room for the HUD on top and the scale bar below.
Camera FitCamera(int dim, const Vec3& min, const Vec3& max, int width, int height);
inline Camera FitCamera(int dim, const WorldBox& box, int width, int height) {
  return FitCamera(dim, box.min, box.max, width, height);
}

/// World -> OpenGL clip coordinates (column vector [x; 1]).
Mat4 WorldToClip(const Camera& camera, int width, int height);
/// View matrix (world -> eye) of a 3D camera; identity for 2D.
Mat4 ViewMatrix(const Camera& camera);

/// A projected point: pixel coordinates, depth in [0, 1] (0 near) and whether it lies in front
/// of the camera (always true in 2D).
struct PixelPoint {
  double x = 0.0, y = 0.0, depth = 0.0;
  bool in_front = true;
};
PixelPoint WorldToPixel(const Camera& camera, int width, int height, const Vec3& world);
/// The same with WorldToClip(camera, width, height) computed once, for many points.
PixelPoint WorldToPixel(const Mat4& world_to_clip, int width, int height, const Vec3& world);
/// Inverse of WorldToPixel for a 2D camera (z = 0).
Vec3 PixelToWorld2D(const Camera& camera, int width, int height, double px, double py);

/// Largest 1, 2 or 5 x 10^k that is <= `approx` (approx > 0).
double NiceLength(double approx);
/// "1 m", "0.5 m", "20 cm" ...: a short label for a length in m.
std::string FormatLength(double metres);

/// A scale bar: the 1, 2 or 5 x 10^k length nearest to a fifth of the image width.
struct ScaleBar {
  double length_m = 1.0;
  double length_px = 100.0;
  std::string label;
};
ScaleBar ChooseScaleBar(double metres_per_pixel, int width);

/// Spacing of the 3D ground grid for a camera: a round length about a tenth of the box.
double GroundGridSpacing(const Camera& camera);

/// Integer scale of the HUD font for an image size (2 at 1280 x 720).
int TextScale(int width, int height);

}  // namespace rt
