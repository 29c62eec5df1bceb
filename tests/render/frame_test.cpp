#include "render/frame.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/LU>

namespace rt {
namespace {

RegionFrame Identity() {
  RegionFrame f;
  f.A = f.A_bar = Mat3::Identity();
  f.A_dot = f.A_ddot = f.A_bar_dot = f.A_bar_ddot = Mat3::Zero();
  f.origin = f.origin_dot = f.origin_ddot = Vec3::Zero();
  return f;
}

TEST(FitCamera, TwoDimensionalFramesTheBoxCentredWithBands) {
  const Vec3 lo(-3.0, -1.0, 0.0), hi(5.0, 2.0, 0.0);
  const Camera camera = FitCamera(2, lo, hi, 640, 480);
  EXPECT_EQ(camera.dim, 2);
  EXPECT_GT(camera.metres_per_pixel, 0.0);
  const PixelPoint centre = WorldToPixel(camera, 640, 480, 0.5 * (lo + hi));
  EXPECT_NEAR(centre.x, 320.0, 1e-9);
  EXPECT_NEAR(centre.y, 240.0, 1e-9);
  // wide box: it spans most of the width, and stays clear of the top and bottom bands
  const PixelPoint a = WorldToPixel(camera, 640, 480, lo);
  const PixelPoint b = WorldToPixel(camera, 640, 480, hi);
  EXPECT_NEAR(b.x - a.x, 0.92 * 640, 1e-6);
  EXPECT_GT(std::min(a.y, b.y), 20.0);
  EXPECT_LT(std::max(a.y, b.y), 460.0);
}

TEST(FitCamera, TallBoxIsLimitedByTheHeight) {
  const Camera camera = FitCamera(2, Vec3(0, 0, 0), Vec3(1, 10, 0), 640, 480);
  const PixelPoint a = WorldToPixel(camera, 640, 480, Vec3(0, 0, 0));
  const PixelPoint b = WorldToPixel(camera, 640, 480, Vec3(1, 10, 0));
  EXPECT_GT(std::min(a.y, b.y), 20.0);
  EXPECT_LT(std::max(a.y, b.y), 460.0);
  EXPECT_GT(std::abs(a.y - b.y), 300.0);
}

TEST(FitCamera, DegenerateBoxStillGivesAView) {
  const Camera camera = FitCamera(2, Vec3(1, 1, 0), Vec3(1, 1, 0), 320, 240);
  EXPECT_TRUE(std::isfinite(camera.metres_per_pixel));
  EXPECT_GT(camera.metres_per_pixel, 0.0);
  const Camera fallback = FitCamera(2, WorldBox{}, 320, 240);  // empty box
  EXPECT_GT(fallback.metres_per_pixel, 0.0);
}

TEST(FitCamera, ThreeDimensionalKeepsEveryCornerInView) {
  const Vec3 lo(-4.0, -2.0, 0.0), hi(6.0, 3.0, 2.5);
  const Camera camera = FitCamera(3, lo, hi, 1280, 720);
  EXPECT_EQ(camera.dim, 3);
  double x_lo = 1e9, x_hi = -1e9;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                 (corner & 4) ? hi.z() : lo.z());
    const PixelPoint q = WorldToPixel(camera, 1280, 720, p);
    EXPECT_TRUE(q.in_front);
    EXPECT_GT(q.depth, 0.0);
    EXPECT_LT(q.depth, 1.0);
    EXPECT_GE(q.x, 0.0);
    EXPECT_LE(q.x, 1280.0);
    EXPECT_GT(q.y, 20.0);
    EXPECT_LT(q.y, 700.0);
    x_lo = std::min(x_lo, q.x);
    x_hi = std::max(x_hi, q.x);
  }
  // it fills the view and is centred
  EXPECT_NEAR(0.5 * (x_lo + x_hi), 640.0, 20.0);
  const PixelPoint target = WorldToPixel(camera, 1280, 720, camera.target);
  EXPECT_NEAR(target.x, 640.0, 1e-6);
  EXPECT_NEAR(target.y, 360.0, 1e-6);
  EXPECT_EQ(camera.bounds_min, lo);
  EXPECT_EQ(camera.bounds_max, hi);
}

TEST(Projection, TwoDimensionalRoundTripAndOrientation) {
  Camera camera;
  camera.dim = 2;
  camera.centre = Vec3(2.0, -1.0, 0.0);
  camera.metres_per_pixel = 0.05;
  const PixelPoint c = WorldToPixel(camera, 200, 100, camera.centre);
  EXPECT_DOUBLE_EQ(c.x, 100.0);
  EXPECT_DOUBLE_EQ(c.y, 50.0);
  // +x right, +y up (smaller pixel row)
  const PixelPoint right = WorldToPixel(camera, 200, 100, Vec3(2.5, -1.0, 0.0));
  const PixelPoint up = WorldToPixel(camera, 200, 100, Vec3(2.0, -0.5, 0.0));
  EXPECT_NEAR(right.x, 110.0, 1e-9);
  EXPECT_NEAR(up.y, 40.0, 1e-9);
  const Vec3 back = PixelToWorld2D(camera, 200, 100, 37.5, 81.25);
  const PixelPoint again = WorldToPixel(camera, 200, 100, back);
  EXPECT_NEAR(again.x, 37.5, 1e-9);
  EXPECT_NEAR(again.y, 81.25, 1e-9);
}

TEST(Projection, ViewMatrixLooksDownMinusZ) {
  Camera camera;
  camera.dim = 3;
  camera.eye = Vec3(0, -10, 0);
  camera.target = Vec3::Zero();
  const Eigen::Vector4d p = ViewMatrix(camera) * Eigen::Vector4d(0, 0, 0, 1);
  EXPECT_NEAR(p.z(), -10.0, 1e-12);
  const PixelPoint behind = WorldToPixel(camera, 100, 100, Vec3(0, -20, 0));
  EXPECT_FALSE(behind.in_front);
  // +z world is up on screen
  const PixelPoint above = WorldToPixel(camera, 100, 100, Vec3(0, 0, 1));
  EXPECT_LT(above.y, 50.0);
}

TEST(ScaleBar, RoundLengths) {
  EXPECT_DOUBLE_EQ(NiceLength(0.7), 0.5);
  EXPECT_DOUBLE_EQ(NiceLength(1.0), 1.0);
  EXPECT_DOUBLE_EQ(NiceLength(3.3), 2.0);
  EXPECT_DOUBLE_EQ(NiceLength(9.99), 5.0);
  EXPECT_DOUBLE_EQ(NiceLength(12.0), 10.0);
  EXPECT_EQ(FormatLength(1.0), "1 m");
  EXPECT_EQ(FormatLength(20.0), "20 m");
  EXPECT_EQ(FormatLength(0.5), "50 cm");
  EXPECT_EQ(FormatLength(0.2), "20 cm");
  EXPECT_EQ(FormatLength(0.002), "2 mm");
  for (double mpp : {0.001, 0.0137, 0.02, 0.05, 0.31, 2.0}) {
    const ScaleBar bar = ChooseScaleBar(mpp, 1280);
    EXPECT_GE(bar.length_px, 1280 / 10.0) << mpp;
    EXPECT_LE(bar.length_px, 1280 / 3.0) << mpp;
    EXPECT_NEAR(bar.length_px * mpp, bar.length_m, 1e-12);
    EXPECT_DOUBLE_EQ(NiceLength(bar.length_m), bar.length_m);
  }
  EXPECT_EQ(ChooseScaleBar(0.01, 1000).label, "2 m");  // a fifth is 2 m exactly
}

TEST(RegionBoxes, TBoxOfRows) {
  Region ellipse{2, {MakeEllipsoid(Vec3(1, 2, 0), Vec3(3, 1, 1))}};
  WorldBox box = RegionTBox(ellipse);
  EXPECT_EQ(box.min, Vec3(-2, 1, 0));
  EXPECT_EQ(box.max, Vec3(4, 3, 0));
  Region ring{2, MakeAnnulus(Vec3::Zero(), Vec3(1, 1, 1), Vec3(2, 2, 2))};
  box = RegionTBox(ring);
  EXPECT_EQ(box.min, Vec3(-2, -2, 0));
  EXPECT_EQ(box.max, Vec3(2, 2, 0));
  Region cut{3, {MakeHalfSpace(Vec3::Zero(), Vec3::UnitX(), 0.0)}};
  EXPECT_TRUE(RegionTBox(cut).Empty());
  Region two{
      3, {MakeEllipsoid(Vec3::Zero(), Vec3(2, 2, 2)), MakeEllipsoid(Vec3(1, 0, 0), Vec3(2, 1, 1))}};
  box = RegionTBox(two);
  EXPECT_EQ(box.min, Vec3(-1, -1, -1));
  EXPECT_EQ(box.max, Vec3(2, 1, 1));
}

TEST(RegionBoxes, WorldBoxFollowsTheFrame) {
  Region ellipse{2, {MakeEllipsoid(Vec3::Zero(), Vec3(3, 1, 1))}};
  RegionFrame f = Identity();
  const double a = std::numbers::pi / 2;
  f.A_bar << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  f.A = f.A_bar.inverse();
  f.origin = Vec3(10, 0, 0);
  const WorldBox box = RegionWorldBox(ellipse, f);
  EXPECT_NEAR(box.min.x(), 9.0, 1e-12);
  EXPECT_NEAR(box.max.x(), 11.0, 1e-12);
  EXPECT_NEAR(box.min.y(), -3.0, 1e-12);
  EXPECT_NEAR(box.max.y(), 3.0, 1e-12);
}

TEST(ValidateFrame, NamesTheBrokenRule) {
  FrameDescription frame;
  EXPECT_NO_THROW(ValidateFrame(frame));
  frame.camera.dim = 3;
  EXPECT_THROW(ValidateFrame(frame), std::invalid_argument);
  frame.camera.dim = 2;
  for (int l = 0; l <= kMaxRenderRows; ++l)
    frame.region.rows.push_back(MakeEllipsoid(Vec3::Zero(), Vec3::Ones()));
  try {
    ValidateFrame(frame);
    FAIL() << "too many rows accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at most 16"), std::string::npos) << e.what();
  }
  frame.region.rows.resize(1);
  EXPECT_NO_THROW(ValidateFrame(frame));
  frame.robots.push_back({Vec3::Zero(), -0.1, FrameRobot::State::kInside});
  EXPECT_THROW(ValidateFrame(frame), std::invalid_argument);
}

TEST(Palette, StatesHaveDistinctColours) {
  const Rgba in = RobotColour(FrameRobot::State::kInside);
  const Rgba out = RobotColour(FrameRobot::State::kOutside);
  const Rgba close = RobotColour(FrameRobot::State::kTooClose);
  EXPECT_GT(in.g, in.r);        // green
  EXPECT_GT(out.r, out.b);      // orange
  EXPECT_GT(close.r, close.g);  // red
  EXPECT_NE(out.g, close.g);
}

TEST(TextScale, GrowsWithTheImage) {
  EXPECT_EQ(TextScale(320, 240), 1);
  EXPECT_EQ(TextScale(1280, 720), 2);
  EXPECT_EQ(TextScale(1920, 1080), 3);
  EXPECT_EQ(TextScale(16, 16), 1);
}

TEST(Obstacles, OutlinesAreCounterClockwiseAtTheirPlacement) {
  FrameObstacle disc;
  disc.shape = ObstacleShape::kSphere;
  disc.center = Vec3(1.0, 0.0, 0.0);
  disc.radius = 0.5;
  disc.rotation = AxisAngleRotation(Vec3::UnitZ(), 0.5 * std::numbers::pi);
  disc.origin = Vec3(2.0, 3.0, 0.0);
  const std::vector<Vec3> ring = ObstacleOutline2D(disc, 32);
  ASSERT_EQ(ring.size(), 32u);
  const Vec3 centre(2.0, 4.0, 0.0);  // the rotation takes (1, 0) to (0, 1)
  double area = 0.0;
  for (size_t k = 0; k < ring.size(); ++k) {
    EXPECT_NEAR((ring[k] - centre).norm(), 0.5, 1e-12);
    const Vec3 &p = ring[k], &q = ring[(k + 1) % ring.size()];
    area += 0.5 * (p.x() * q.y() - q.x() * p.y());
  }
  EXPECT_GT(area, 0.0);  // counter-clockwise
  EXPECT_NEAR(area, 0.5 * 32 * 0.25 * std::sin(2.0 * std::numbers::pi / 32), 1e-12);

  FrameObstacle box;
  box.shape = ObstacleShape::kBox;
  box.half_extents = Vec3(1.0, 0.5, 0.0);
  box.orientation = AxisAngleRotation(Vec3::UnitZ(), 0.3);
  const std::vector<Vec3> corners = ObstacleOutline2D(box);
  ASSERT_EQ(corners.size(), 4u);
  for (const Vec3& c : corners) {
    const Vec3 local = box.orientation.transpose() * c;
    EXPECT_NEAR(std::abs(local.x()), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(local.y()), 0.5, 1e-12);
  }

  FrameObstacle capsule;
  capsule.shape = ObstacleShape::kCapsule;
  capsule.from = Vec3(0.0, 0.0, 0.0);
  capsule.to = Vec3(0.0, 2.0, 0.0);
  capsule.radius = 0.25;
  for (const Vec3& p : ObstacleOutline2D(capsule)) {
    // every outline point lies on the capsule's surface: 0.25 m from the segment
    const double along = std::clamp(p.y(), 0.0, 2.0);
    EXPECT_NEAR((p - Vec3(0.0, along, 0.0)).norm(), 0.25, 1e-12);
  }

  FrameObstacle polygon;
  polygon.shape = ObstacleShape::kPolygon;
  polygon.vertices = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  polygon.origin = Vec3(5.0, 0.0, 0.0);
  const std::vector<Vec3> v = ObstacleOutline2D(polygon);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[1], Vec3(6.0, 0.0, 0.0));
}

TEST(Obstacles, PlacedAtTheFrameTime) {
  Obstacle o;
  o.shape = ObstacleShape::kSphere;
  o.dim = 2;
  o.radius = 0.4;
  o.motion.origin[0] = TimeFunction::Ramp(1.0, 2.0);  // x = 1 + 2 t
  for (const double t : {0.0, 0.5, 2.0}) {
    const FrameObstacle placed = PlaceObstacle(o, t);
    EXPECT_EQ(placed.origin, EvaluateObstaclePose(o, t).origin);
    EXPECT_NEAR(placed.origin.x(), 1.0 + 2.0 * t, 1e-12);
    const WorldBox box = ObstacleWorldBox(o, t);
    EXPECT_NEAR(box.min.x(), 1.0 + 2.0 * t - 0.4, 1e-12);
    EXPECT_EQ(box.min.z(), 0.0);
  }
}

TEST(Obstacles, ValidateFrameRefusesABrokenObstacle) {
  FrameDescription frame;
  frame.camera.dim = 2;
  FrameObstacle mesh;
  mesh.shape = ObstacleShape::kMesh;  // no triangles, and in 2D
  frame.obstacles = {mesh};
  EXPECT_THROW(ValidateFrame(frame), std::invalid_argument);
  frame.obstacles[0].shape = ObstacleShape::kSphere;
  frame.obstacles[0].origin = Vec3(std::nan(""), 0, 0);
  EXPECT_THROW(ValidateFrame(frame), std::invalid_argument);
  frame.obstacles[0].origin = Vec3::Zero();
  EXPECT_NO_THROW(ValidateFrame(frame));
}

}  // namespace
}  // namespace rt
