#include "render/rasterizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include <Eigen/LU>

#include "core/triangle_mesh.h"
#include "render/png_writer.h"
#include "tests/render/sample_frames.h"

// Under LeakSanitizer (the debug-asan preset): libOSMesa keeps a few hundred bytes of
// framebuffer records for the life of the process, freed by no API call. Not ours.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }

namespace rt {
namespace {

constexpr int kWidth = 320, kHeight = 240;

/// One renderer for the whole test program, created headless (no DISPLAY).
OffscreenRenderer& Renderer() {
  static OffscreenRenderer renderer = [] {
    unsetenv("DISPLAY");  // headless: OSMesa needs no display
    return OffscreenRenderer(kWidth, kHeight);
  }();
  return renderer;
}

using Pixel = std::array<uint8_t, 4>;

Pixel Bytes(const Rgba& c) {
  auto byte = [](float v) { return static_cast<uint8_t>(std::lround(255.0f * v)); };
  return {byte(c.r), byte(c.g), byte(c.b), byte(c.a)};
}

/// `top` (straight alpha) blended over an opaque `bottom`.
Rgba Over(const Rgba& top, const Rgba& bottom) {
  return {top.r * top.a + bottom.r * (1 - top.a), top.g * top.a + bottom.g * (1 - top.a),
          top.b * top.a + bottom.b * (1 - top.a), 1.0f};
}

::testing::AssertionResult Near(const Pixel& actual, const Pixel& expected, int tolerance) {
  for (int k = 0; k < 4; ++k)
    if (std::abs(actual[k] - expected[k]) > tolerance)
      return ::testing::AssertionFailure()
             << "pixel (" << int(actual[0]) << ", " << int(actual[1]) << ", " << int(actual[2])
             << ", " << int(actual[3]) << ") expected (" << int(expected[0]) << ", "
             << int(expected[1]) << ", " << int(expected[2]) << ", " << int(expected[3]) << ") +- "
             << tolerance;
  return ::testing::AssertionSuccess();
}

RegionFrame Frame(const Mat3& A_bar, const Vec3& origin) {
  RegionFrame f;
  f.A_bar = A_bar;
  f.A = A_bar.inverse();
  f.A_dot = f.A_ddot = f.A_bar_dot = f.A_bar_ddot = Mat3::Zero();
  f.origin = origin;
  f.origin_dot = f.origin_ddot = Vec3::Zero();
  return f;
}

/// A bare 2D frame: a 10 m x 7.5 m view centred on the world origin, 32 px/m, no overlays.
FrameDescription Empty2D() {
  FrameDescription frame;
  frame.dim = 2;
  frame.width = kWidth;
  frame.height = kHeight;
  frame.legend = false;
  frame.scale_bar = false;
  frame.camera.dim = 2;
  frame.camera.centre = Vec3::Zero();
  frame.camera.metres_per_pixel = 10.0 / kWidth;
  frame.region.dim = 2;
  frame.region_frame = Frame(Mat3::Identity(), Vec3::Zero());
  return frame;
}

Pixel At(const Image& image, const Camera& camera, const Vec3& world) {
  const PixelPoint q = WorldToPixel(camera, image.width, image.height, world);
  return image.At(static_cast<int>(std::floor(q.x)), static_cast<int>(std::floor(q.y)));
}

const Pixel kBackground = Bytes(palette::kBackground);
const Pixel kFill = Bytes(Over(palette::kRegionFill, palette::kBackground));

TEST(Rasterizer, ImageHasTheFrameSizeAndIsOpaque) {
  const Image image = Renderer().Render(Empty2D());
  EXPECT_EQ(image.width, kWidth);
  EXPECT_EQ(image.height, kHeight);
  ASSERT_EQ(image.rgba.size(), static_cast<size_t>(kWidth) * kHeight * 4);
  for (size_t i = 3; i < image.rgba.size(); i += 4) ASSERT_EQ(image.rgba[i], 255);
  EXPECT_NE(Renderer().GlInfo().find("Mesa"), std::string::npos) << Renderer().GlInfo();
}

TEST(Rasterizer, RobotsHaveTheirStateColours) {
  FrameDescription frame = Empty2D();
  frame.robots = {{Vec3(-3, 1, 0), 0.3, FrameRobot::State::kInside},
                  {Vec3(0, -2, 0), 0.3, FrameRobot::State::kOutside},
                  {Vec3(3, 2, 0), 0.3, FrameRobot::State::kTooClose},
                  // far smaller than a pixel: drawn 2 px wide anyway
                  {Vec3(2, -2, 0), 1e-4, FrameRobot::State::kTooClose}};
  const Image image = Renderer().Render(frame);
  for (const FrameRobot& robot : frame.robots)
    EXPECT_TRUE(Near(At(image, frame.camera, robot.position), Bytes(RobotColour(robot.state)), 2))
        << robot.position.transpose();
  // off the robots: background
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-3, -1, 0)), kBackground, 0));
  // the disc has its true radius: 0.3 m is 9.6 px; a point 0.25 m off centre is inside it
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-3.0, 1.2, 0)),
                   Bytes(RobotColour(FrameRobot::State::kInside)), 2));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-3.0, 1.5, 0)), kBackground, 0));
}

TEST(Rasterizer, RegionInsideIsFillAndOutsideIsBackground) {
  FrameDescription frame = Empty2D();
  frame.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(2.0, 1.0, 1.0))};
  const Image image = Renderer().Render(frame);
  // (the region's origin carries a small cross: probe beside it)
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-0.4, -0.4, 0)), kFill, 2));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(1.8, 0, 0)), kFill, 2));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(2.3, 0, 0)), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(0, 1.2, 0)), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-4, 3, 0)), kBackground, 0));
  // the outline sits on the boundary: darker than the fill
  const Pixel edge = At(image, frame.camera, Vec3(2.0, 0, 0));
  EXPECT_LT(edge[0] + edge[1] + edge[2], kFill[0] + kFill[1] + kFill[2] - 60);
}

TEST(Rasterizer, AnnulusHoleShowsBackground) {
  FrameDescription frame = Empty2D();
  frame.region.rows = MakeAnnulus(Vec3::Zero(), Vec3(1.0, 1.0, 1.0), Vec3(3.0, 3.0, 1.0));
  const Image image = Renderer().Render(frame);
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-0.4, -0.4, 0)), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(0.5, 0.3, 0)), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(2.0, 0, 0)), kFill, 2));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(0, -2.0, 0)), kFill, 2));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(3.5, 0, 0)), kBackground, 0));
}

TEST(Rasterizer, HalfSpaceAndSuperellipseRows) {
  FrameDescription frame = Empty2D();
  // a rounded square |x/2|^8 + |y/2|^8 <= 1, cut by x <= 0.5
  frame.region.rows = {MakeSuperellipsoid(Vec3::Zero(), Vec3(2, 2, 1), 8.0),
                       MakeHalfSpace(Vec3::Zero(), Vec3::UnitX(), 0.5)};
  const Image image = Renderer().Render(frame);
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-1.8, 1.8, 0)), kFill, 2));  // near its corner
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(0.2, 0, 0)), kFill, 2));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(1.0, 0, 0)), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-2.2, 0, 0)), kBackground, 0));
}

TEST(Rasterizer, RotatedScaledFrameMovesTheRegion) {
  FrameDescription frame = Empty2D();
  frame.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(2.0, 0.5, 1.0))};  // long along T_x
  const Vec3 probe_x(2.5, 1.0, 0), probe_y(1.0, 3.5, 0);                   // world points
  // untransformed, centred at the world origin: neither probe is inside
  Image image = Renderer().Render(frame);
  EXPECT_TRUE(Near(At(image, frame.camera, probe_x), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, probe_y), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(1.5, 0, 0)), kFill, 2));
  // rotated by 90 deg, scaled by 1.5 and moved to (1, 1): the long axis now runs along world
  // y, reaching 3 m from the origin
  const double a = std::numbers::pi / 2;
  Mat3 rotation;
  rotation << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  const Mat3 scale = Vec3(1.5, 1.5, 1.0).asDiagonal();
  frame.region_frame = Frame(rotation * scale, Vec3(1, 1, 0));
  image = Renderer().Render(frame);
  EXPECT_TRUE(Near(At(image, frame.camera, probe_y), kFill, 2));
  EXPECT_TRUE(Near(At(image, frame.camera, probe_x), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(1, -1.5, 0)), kFill, 2));
  EXPECT_TRUE(Near(At(image, frame.camera, Vec3(-0.5, 1, 0)), kBackground, 0));
}

TEST(Rasterizer, ShearedFrameMovesTheRegion) {
  FrameDescription frame = Empty2D();
  frame.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(2.0, 1.5, 1.0))};
  // at height y = 1 the ellipse spans |x| <= 1.49; sheared by A_bar = [1 1; 0 1] it spans
  // x in [-0.49, 2.49]
  const Vec3 right(2.0, 1.0, 0), left(-1.0, 1.0, 0);
  Image image = Renderer().Render(frame);
  EXPECT_TRUE(Near(At(image, frame.camera, right), kBackground, 0));
  EXPECT_TRUE(Near(At(image, frame.camera, left), kFill, 2));
  Mat3 shear = Mat3::Identity();
  shear(0, 1) = 1.0;
  frame.region_frame = Frame(shear, Vec3::Zero());
  image = Renderer().Render(frame);
  EXPECT_TRUE(Near(At(image, frame.camera, right), kFill, 2));
  EXPECT_TRUE(Near(At(image, frame.camera, left), kBackground, 0));
}

TEST(Rasterizer, EveryFillPixelAgreesWithTheRows) {
  // the exactness claim, checked over the whole image away from the outline
  FrameDescription frame = Empty2D();
  frame.region.rows = MakeAnnulus(Vec3(0.5, 0, 0), Vec3(1.0, 0.6, 1.0), Vec3(3.0, 2.5, 1.0));
  frame.region.rows.push_back(MakeHalfSpace(Vec3::Zero(), Vec3(1, 1, 0), 1.5));
  Mat3 A_bar;
  A_bar << 1.2, 0.3, 0, -0.2, 0.9, 0, 0, 0, 1;
  frame.region_frame = Frame(A_bar, Vec3(-0.5, 0.3, 0));
  const Image image = Renderer().Render(frame);
  int checked = 0;
  for (int y = 0; y < kHeight; y += 3)
    for (int x = 0; x < kWidth; x += 3) {
      const Vec3 world = PixelToWorld2D(frame.camera, kWidth, kHeight, x + 0.5, y + 0.5);
      const Vec3 T = frame.region_frame.A * (world - frame.region_frame.origin);
      const double f = MaxRowValue(frame.region, T);
      if (std::abs(f) < 0.15) continue;  // within a few px of the boundary
      if ((world - frame.region_frame.origin).norm() < 0.3) continue;  // the origin's cross
      ++checked;
      ASSERT_TRUE(Near(image.At(x, y), f < 0 ? kFill : kBackground, 2)) << x << ", " << y;
    }
  EXPECT_GT(checked, 5000);
}

TEST(Rasterizer, TrailsCentrePathHudAndScaleBarAreDrawn) {
  FrameDescription frame = Empty2D();
  frame.hud = "t = 1.00 s";
  frame.scale_bar = true;
  // lines along pixel-row centres (y = 184.5 and 56.5 px)
  const double trail_y = -2.015625, path_y = 1.984375;
  frame.trails = {{Vec3(-4, trail_y, 0), Vec3(-1, trail_y, 0), Vec3(2, trail_y, 0)}};
  frame.centre_path = {Vec3(-4, path_y, 0), Vec3(4, path_y, 0)};
  const Image image = Renderer().Render(frame);
  // the trail is faint at its old end and strong at its new end
  const Pixel old_end = At(image, frame.camera, Vec3(-3.5, trail_y, 0));
  const Pixel new_end = At(image, frame.camera, Vec3(1.8, trail_y, 0));
  EXPECT_LT(kBackground[0] - old_end[0], kBackground[0] - new_end[0]);
  EXPECT_GT(kBackground[0] - new_end[0], 40);
  // the centre path is dashed: along it some pixels are drawn, some are not
  int drawn = 0, gaps = 0;
  for (double x = -3.0; x < 3.0; x += 0.05) {
    const Pixel p = At(image, frame.camera, Vec3(x, path_y, 0));
    (p == kBackground ? gaps : drawn) += 1;
  }
  EXPECT_GT(drawn, 20);
  EXPECT_GT(gaps, 20);
  // HUD text in the top-left corner, the scale bar in the bottom-left one
  int ink = 0, bar = 0;
  const Pixel text = Bytes(palette::kText);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 90; ++x) ink += Near(image.At(x, y), text, 2) ? 1 : 0;
  for (int y = kHeight - 30; y < kHeight; ++y)
    for (int x = 0; x < 120; ++x) bar += Near(image.At(x, y), Bytes(palette::kScaleBar), 2);
  EXPECT_GT(ink, 30);
  EXPECT_GT(bar, 60);
}

TEST(Rasterizer, RejectsMismatchedFrames) {
  FrameDescription frame = Empty2D();
  frame.width = kWidth + 2;
  EXPECT_THROW(Renderer().Render(frame), std::invalid_argument);
  frame = Empty2D();
  frame.camera.dim = 3;
  EXPECT_THROW(Renderer().Render(frame), std::invalid_argument);
  EXPECT_THROW(OffscreenRenderer(0, 10), std::invalid_argument);
}

TEST(Rasterizer, ThreeDimensionalRobotAndBackground) {
  FrameDescription frame;
  frame.dim = 3;
  frame.width = kWidth;
  frame.height = kHeight;
  frame.legend = false;
  frame.region.dim = 3;
  frame.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(2, 1.5, 1))};
  frame.region_frame = Frame(Mat3::Identity(), Vec3(0, 0, 1.5));
  frame.robots = {{Vec3(3.5, 0, 1.0), 0.4, FrameRobot::State::kInside},
                  {Vec3(-3.5, 0, 1.0), 0.4, FrameRobot::State::kOutside}};
  frame.camera = FitCamera(3, Vec3(-4, -2, 0), Vec3(4, 2, 2.5), kWidth, kHeight);
  const Image image = Renderer().Render(frame);
  // a robot's centre: its lit state colour (green dominates)
  const Pixel robot = At(image, frame.camera, frame.robots[0].position);
  EXPECT_GT(robot[1], robot[0] + 50);
  EXPECT_GT(robot[1], robot[2] + 50);
  const Pixel orange = At(image, frame.camera, frame.robots[1].position);
  EXPECT_GT(orange[0], orange[2] + 80);
  // the region: bluish, translucent over the ground
  const Pixel region = At(image, frame.camera, Vec3(0, 0, 1.5));
  EXPECT_GT(region[2], region[0] + 15);
  // the sky above the scene: background
  EXPECT_TRUE(Near(image.At(kWidth / 2, 3), kBackground, 1));
  EXPECT_TRUE(Near(image.At(kWidth - 3, 3), kBackground, 1));
  // a mirroring region frame and an unbounded region still render
  frame.region_frame = Frame(Vec3(-1, 1, 1).asDiagonal(), Vec3(0, 0, 1.5));
  EXPECT_NO_THROW(Renderer().Render(frame));
  frame.region.rows = {MakeHalfSpace(Vec3::Zero(), Vec3(0, 0, 1), 0.0)};
  EXPECT_NO_THROW(Renderer().Render(frame));
}

/// A 2D or 3D obstacle description placed by hand (the app places the scene's).
FrameObstacle Disc(const Vec3& origin, double radius) {
  FrameObstacle o;
  o.shape = ObstacleShape::kSphere;
  o.radius = radius;
  o.origin = origin;
  return o;
}

const Pixel kObstacle = Bytes(palette::kObstacleFill);

TEST(Rasterizer, ObstaclesAreFilledWhereTheyAreAndMoveWithTheirPlacement) {
  FrameDescription frame = Empty2D();
  frame.region.rows = {MakeEllipsoid(Vec3::Zero(), Vec3(2.0, 1.0, 1.0))};
  FrameObstacle box;
  box.shape = ObstacleShape::kBox;
  box.half_extents = Vec3(1.0, 0.3, 0.0);
  box.rotation = AxisAngleRotation(Vec3::UnitZ(), 0.5 * std::numbers::pi);  // now tall
  box.origin = Vec3(3.5, 0.0, 0.0);
  FrameObstacle capsule;
  capsule.shape = ObstacleShape::kCapsule;
  capsule.from = Vec3(-4.0, -3.0, 0.0);
  capsule.to = Vec3(-1.0, -3.0, 0.0);
  capsule.radius = 0.3;
  FrameObstacle triangle;
  triangle.shape = ObstacleShape::kPolygon;
  triangle.vertices = {Vec2(-4.0, 1.0), Vec2(-2.5, 1.0), Vec2(-3.25, 2.5)};
  frame.obstacles = {Disc(Vec3(1.0, 0.0, 0.0), 0.5), box, capsule, triangle};
  frame.robots = {{Vec3(1.0, 0.0, 0.0), 0.1, FrameRobot::State::kInside}};  // on top of the disc
  const Image image = Renderer().Render(frame);
  const Camera& cam = frame.camera;
  // each obstacle's interior has the obstacle colour, over the region's fill too
  EXPECT_TRUE(Near(At(image, cam, Vec3(1.3, 0.0, 0)), kObstacle, 1));  // disc, inside the region
  EXPECT_TRUE(Near(At(image, cam, Vec3(3.5, 0.8, 0)), kObstacle, 1));  // the box is rotated
  EXPECT_TRUE(Near(At(image, cam, Vec3(4.2, 0.0, 0)), kBackground, 0));
  EXPECT_TRUE(Near(At(image, cam, Vec3(-1.1, -3.0, 0)), kObstacle, 1));  // capsule's round end
  EXPECT_TRUE(Near(At(image, cam, Vec3(-2.5, -2.8, 0)), kObstacle, 1));
  EXPECT_TRUE(Near(At(image, cam, Vec3(-2.5, -2.5, 0)), kBackground, 0));
  EXPECT_TRUE(Near(At(image, cam, Vec3(-3.25, 1.5, 0)), kObstacle, 1));  // polygon
  EXPECT_TRUE(Near(At(image, cam, Vec3(-2.6, 2.0, 0)), kBackground, 0));
  // the robot is drawn over the obstacle
  EXPECT_TRUE(
      Near(At(image, cam, Vec3(1.0, 0.0, 0)), Bytes(RobotColour(FrameRobot::State::kInside)), 2));
  // the edge is darker than the fill
  const Pixel edge = At(image, cam, Vec3(1.0, 0.5, 0));
  EXPECT_LT(edge[0] + edge[1] + edge[2], kObstacle[0] + kObstacle[1] + kObstacle[2] - 40);

  // the same disc placed elsewhere (a moving obstacle at a later frame): the colour moves with it
  frame.obstacles = {Disc(Vec3(-1.0, 2.5, 0.0), 0.5)};
  frame.robots.clear();
  const Image moved = Renderer().Render(frame);
  EXPECT_TRUE(Near(At(moved, cam, Vec3(-1.0, 2.5, 0)), kObstacle, 1));
  EXPECT_FALSE(Near(At(moved, cam, Vec3(1.3, 0.0, 0)), kObstacle, 30));
  EXPECT_TRUE(Near(At(moved, cam, Vec3(1.3, 0.0, 0)), kFill, 2));
}

TEST(Rasterizer, ObstaclesAreLitSurfacesIn3D) {
  FrameDescription frame;
  frame.dim = 3;
  frame.width = kWidth;
  frame.height = kHeight;
  frame.legend = false;
  frame.camera = FitCamera(3, Vec3(-4, -2, 0), Vec3(4, 2, 2.5), kWidth, kHeight);
  FrameObstacle cube;
  cube.shape = ObstacleShape::kMesh;
  auto mesh = std::make_shared<TriangleMesh>();
  for (int k = 0; k < 8; ++k)
    mesh->vertices.emplace_back((k & 1) ? 0.5 : -0.5, (k & 2) ? 0.5 : -0.5, (k & 4) ? 0.5 : -0.5);
  mesh->faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  cube.mesh = mesh;
  cube.origin = Vec3(-2.5, 0.0, 1.0);
  FrameObstacle capsule;
  capsule.shape = ObstacleShape::kCapsule;
  capsule.from = Vec3(0.0, 0.0, 0.3);
  capsule.to = Vec3(0.0, 0.0, 2.0);
  capsule.radius = 0.3;
  capsule.origin = Vec3(2.5, 0.0, 0.0);
  FrameObstacle box;
  box.shape = ObstacleShape::kBox;
  box.half_extents = Vec3(0.4, 0.4, 0.4);
  box.origin = Vec3(0.0, 0.0, 1.0);
  frame.obstacles = {Disc(Vec3(0.0, 0.0, 2.2), 0.35), cube, capsule, box};
  const Image image = Renderer().Render(frame);
  const auto brownish = [](const Pixel& p) {
    return p[0] > p[1] + 12 && p[0] > p[2] + 15 && p[0] < 230;  // not the near-white background
  };
  for (const Vec3& x :
       {Vec3(0.0, 0.0, 2.2), Vec3(-2.5, 0.0, 1.0), Vec3(2.5, 0.0, 1.2), Vec3(0.0, 0.0, 1.0)})
    EXPECT_TRUE(brownish(At(image, frame.camera, x)))
        << x.transpose() << ": " << int(At(image, frame.camera, x)[0]) << " "
        << int(At(image, frame.camera, x)[1]) << " " << int(At(image, frame.camera, x)[2]);
  if (const char* dump = std::getenv("REGIONTRACK_DUMP_FRAME")) WritePng(image, dump);
  // moved: the colour follows the placement
  frame.obstacles = {Disc(Vec3(-3.0, 0.0, 2.0), 0.35)};
  const Image moved = Renderer().Render(frame);
  EXPECT_TRUE(brownish(At(moved, frame.camera, Vec3(-3.0, 0.0, 2.0))));
  EXPECT_FALSE(brownish(At(moved, frame.camera, Vec3(0.0, 0.0, 2.2))));
}

TEST(Rasterizer, RenderingIsRepeatable) {
  const FrameDescription frame = sample::SampleFrame(2, kWidth, kHeight);
  const Image a = Renderer().Render(frame);
  Image b;
  Renderer().RenderInto(frame, b);
  EXPECT_EQ(a.rgba, b.rgba);
}

/// Compares a render with its committed golden PNG; REGIONTRACK_UPDATE_GOLDEN=1 rewrites it.
void CheckGolden(const FrameDescription& frame, const std::string& name) {
  const Image image = Renderer().Render(frame);
  const std::string golden = std::string(REGIONTRACK_SOURCE_DIR) + "/tests/render/golden/" + name;
  const char* update = std::getenv("REGIONTRACK_UPDATE_GOLDEN");
  if (update != nullptr && std::string(update) == "1") {
    WritePng(image, golden);
    GTEST_SKIP() << "rewrote " << golden;
  }
  ASSERT_TRUE(std::filesystem::exists(golden))
      << golden << " is missing; create it with REGIONTRACK_UPDATE_GOLDEN=1";
  const Image expected = ReadPng(golden);
  ASSERT_EQ(expected.width, image.width);
  ASSERT_EQ(expected.height, image.height);
  // Mesa versions may rasterise edges a little differently: count clearly different pixels
  size_t different = 0;
  for (size_t i = 0; i < image.rgba.size(); i += 4) {
    bool far = false;
    for (int k = 0; k < 4; ++k)
      far = far || std::abs(image.rgba[i + k] - expected.rgba[i + k]) > 32;
    different += far ? 1 : 0;
  }
  const double fraction = static_cast<double>(different) / (image.width * image.height);
  if (fraction >= 0.01) {
    const std::string actual =
        (std::filesystem::temp_directory_path() / ("actual_" + name)).string();
    WritePng(image, actual);
    ADD_FAILURE() << 100 * fraction << "% of pixels differ from " << golden << " by > 32 levels; "
                  << "this render is " << actual << " (REGIONTRACK_UPDATE_GOLDEN=1 accepts it)";
  }
}

TEST(Golden, SampleFrame2D) {
  CheckGolden(sample::SampleFrame(2, kWidth, kHeight), "frame_2d.png");
}
TEST(Golden, SampleFrame3D) {
  CheckGolden(sample::SampleFrame(3, kWidth, kHeight), "frame_3d.png");
}

}  // namespace
}  // namespace rt
