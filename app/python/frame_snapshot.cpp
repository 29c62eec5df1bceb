#include "app/python/frame_snapshot.h"

#include <fmt/format.h>

#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "core/region_metrics.h"
#include "render/frame.h"
#include "render/rasterizer.h"

namespace rt {
namespace {

/// Robots' start and the region over the whole run, as FrameRecorder frames a run.
WorldBox RunBounds(const Scene& scene) {
  WorldBox box;
  for (const RobotSpec& r : scene.robots) {
    box.Extend(Vec3(r.position - Vec3::Constant(r.radius)));
    box.Extend(Vec3(r.position + Vec3::Constant(r.radius)));
  }
  const int samples = 200;
  for (int k = 0; k <= samples; ++k) {
    const double t = scene.duration * k / samples;
    box.Extend(RegionWorldBox(scene.controller.region, EvaluateMotion(scene.controller.motion, t)));
  }
  if (scene.dim == 2) box.min.z() = box.max.z() = 0.0;
  return box;
}

}  // namespace

Image RenderSnapshot(const Simulation& sim, int width, int height) {
  if (width < 16 || height < 16) throw std::invalid_argument("size must be at least 16x16");
  const Scene& s = sim.scene();
  const int n = s.n_robots();
  const double time = sim.time();
  const auto& x = sim.current_positions();

  FrameDescription frame;
  frame.dim = s.dim;
  frame.width = width;
  frame.height = height;
  frame.time = time;
  frame.region = s.controller.region;
  frame.region_frame = EvaluateMotion(s.controller.motion, time);
  frame.camera = FitCamera(s.dim, RunBounds(s), width, height);
  frame.robots.resize(n);
  const double r_safe = s.controller.gains.front().r, R = s.controller.gains.front().R;
  const double close = r_safe + 0.1 * (R - r_safe);
  // nearest neighbour in T space at the frame's time, from the positions (O(N^2): a picture)
  std::vector<Vec3> T(n);
  for (int i = 0; i < n; ++i) T[i] = frame.region_frame.A * (x[i] - frame.region_frame.origin);
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j)
      if (j != i) nearest = std::min(nearest, (T[i] - T[j]).norm());
    const bool in =
        RegionWorldDistance(s.controller.region, frame.region_frame, x[i]) <= s.inside_tolerance;
    inside += in;
    FrameRobot& robot = frame.robots[i];
    robot.position = x[i];
    robot.radius = s.robots[i].radius;
    robot.state = nearest < close ? FrameRobot::State::kTooClose
                  : in            ? FrameRobot::State::kInside
                                  : FrameRobot::State::kOutside;
  }
  frame.centre_path = {frame.region_frame.origin};
  frame.hud = fmt::format("t = {:6.2f} s   {}   max |tau| = {:.3g} N   inside {}/{}", time,
                          ControllerName(s.controller.kind), sim.metrics().max_tau, inside, n);

  // one OSMesa context per size, kept for the next frame (creating one costs milliseconds)
  // (never destroyed: Mesa's own teardown at interpreter exit comes in no fixed order)
  static std::mutex mutex;
  static OffscreenRenderer* renderer = nullptr;
  std::lock_guard<std::mutex> lock(mutex);
  if (!renderer || renderer->width() != width || renderer->height() != height) {
    delete renderer;
    renderer = nullptr;
    renderer = new OffscreenRenderer(width, height);
  }
  return renderer->Render(frame);
}

}  // namespace rt
