// Tests for app/output/frame_recorder (the one place a frame's drawing is built):
//  - DescribeFrame lists the scene's obstacles where their motion puts them at the frame time
//    (gate3d's tumbling rock, a moving 2D disc), with the mesh's triangles, and RunBounds holds
//    the obstacles over the whole run;
//  - rendered, the obstacle colour sits at the obstacle's projected position and moves with a
//    moving obstacle (2D end to end through OffscreenRenderer);
//  - a scene without obstacles gets none.
#include "app/output/frame_recorder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/triangle_mesh.h"
#include "render/rasterizer.h"
#include "scenes/scene_loader.h"

namespace rt {
namespace {

std::string ScenePath(const std::string& name) {
  return std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name + ".yaml";
}

FrameDescription Describe(const Simulation& sim, double t, int width, int height) {
  const Scene& s = sim.scene();
  std::vector<Vec3> x, T;
  const RegionFrame rf = EvaluateMotion(s.controller.motion, t);
  for (const RobotSpec& r : s.robots) {
    x.push_back(r.position);
    T.push_back(rf.A * (r.position - rf.origin));
  }
  FrameDescription frame;
  DescribeFrame(sim, t, x, T, nullptr, FitCamera(s.dim, RunBounds(s), width, height), width, height,
                frame);
  return frame;
}

TEST(FrameRecorder, DescribesTheObstaclesAtTheFrameTime) {
  const Scene scene = LoadSceneFile(ScenePath("gate3d"), {"duration=1"});
  const Simulation sim(scene);
  const Obstacle& rock = scene.controller.obstacles.obstacles.at(0);
  for (const double t : {0.0, 7.5, 16.0}) {
    const FrameDescription frame = Describe(sim, t, 320, 240);
    ASSERT_EQ(frame.obstacles.size(), 1u);
    const FrameObstacle& o = frame.obstacles[0];
    const ObstaclePose pose = EvaluateObstaclePose(rock, t);
    EXPECT_EQ(o.shape, ObstacleShape::kMesh);
    EXPECT_EQ(o.origin, pose.origin);
    EXPECT_EQ(o.rotation, pose.rotation);
    ASSERT_NE(o.mesh, nullptr);
    EXPECT_EQ(o.mesh->faces.size(), rock.mesh->Triangles()->faces.size());
    EXPECT_NEAR(o.origin.y(), 8.0 - 0.5 * t, 1e-12);  // the scene's motion
    EXPECT_NO_THROW(ValidateFrame(frame));
  }
  // the run's box holds the rock over the whole run (it crosses y = 8 .. -12 in 40 s)
  const Scene full = LoadSceneFile(ScenePath("gate3d"), {});
  const WorldBox box = RunBounds(full);
  EXPECT_GT(box.max.y(), 8.5);
  EXPECT_LT(box.min.y(), -11.5);

  const Simulation plain(LoadSceneFile(ScenePath("paper2d"), {"duration=1"}));
  EXPECT_TRUE(Describe(plain, 0.5, 320, 240).obstacles.empty());
}

TEST(FrameRecorder, ObstacleColourIsWhereTheObstacleIsAndMovesWithIt) {
  // one disc crossing the view along x at 1 m/s, one static box
  const std::string yaml =
      "name: moving_disc\ndim: 2\nduration: 6.0\ndt: 0.01\nrobots:\n"
      "  layout: {type: grid, counts: [2, 2], spacing: 0.8, center: [0.0, -3.0]}\n"
      "  radius: 0.1\n  mass: 1.0\n  damping: 1.0\n"
      "region:\n  rows: [{shape: ellipse, semi_axes: [1.5, 1.5], center: [0.0, -3.0]}]\n"
      "obstacles:\n"
      "  - {shape: sphere, center: [0.0, 0.0], radius: 0.6,\n"
      "     motion: {origin: [{ramp: {initial: -3.0, rate: 1.0}}, 1.5]}}\n"
      "  - {shape: box, center: [3.5, -3.0], half_extents: [0.4, 1.0], rotation: 0.2}\n";
  const Scene scene = LoadSceneString(yaml, "moving_disc.yaml");
  const Simulation sim(scene);
  unsetenv("DISPLAY");
  OffscreenRenderer renderer(320, 240);
  auto byte = [](float v) { return static_cast<int>(std::lround(255.0f * v)); };
  const Rgba fill = palette::kObstacleFill;
  auto is_obstacle = [&](const Image& image, const Camera& camera, const Vec3& x) {
    const PixelPoint q = WorldToPixel(camera, image.width, image.height, x);
    const auto p = image.At(static_cast<int>(std::floor(q.x)), static_cast<int>(std::floor(q.y)));
    return std::abs(p[0] - byte(fill.r)) <= 1 && std::abs(p[1] - byte(fill.g)) <= 1 &&
           std::abs(p[2] - byte(fill.b)) <= 1;
  };
  const Vec3 box_centre(3.5, -3.0, 0.0);
  Vec3 previous = Vec3::Constant(std::nan(""));
  for (const double t : {0.0, 3.0, 6.0}) {
    const FrameDescription frame = Describe(sim, t, 320, 240);
    const Image image = renderer.Render(frame);
    const Vec3 disc(-3.0 + t, 1.5, 0.0);
    EXPECT_TRUE(is_obstacle(image, frame.camera, disc)) << "t = " << t;
    EXPECT_TRUE(is_obstacle(image, frame.camera, box_centre)) << "t = " << t;
    if (previous.allFinite()) {  // where the disc was a frame ago is no longer covered
      EXPECT_FALSE(is_obstacle(image, frame.camera, previous)) << "t = " << t;
    }
    previous = disc;
  }
}

}  // namespace
}  // namespace rt
