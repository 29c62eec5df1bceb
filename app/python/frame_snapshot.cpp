#include "app/python/frame_snapshot.h"

#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "app/common/option_bounds.h"

#include "app/output/frame_recorder.h"
#include "render/frame.h"
#include "render/rasterizer.h"

namespace rt {

void CheckFrameSize(int64_t width, int64_t height) {
  if (width < kMinFrameSide || width > kMaxFrameSide || height < kMinFrameSide ||
      height > kMaxFrameSide)
    throw std::invalid_argument("size must be (width, height), each an integer in [" +
                                std::to_string(kMinFrameSide) + ", " +
                                std::to_string(kMaxFrameSide) + "] pixels, not (" +
                                std::to_string(width) + ", " + std::to_string(height) + ")");
}

Image RenderSnapshot(const Simulation& sim, int width, int height) {
  CheckFrameSize(width, height);  // before the renderer allocates width x height x 4 bytes
  const Scene& s = sim.scene();
  const int n = s.n_robots();
  const double time = sim.time();
  const auto& x = sim.current_positions();

  // the frame as `run --frames` draws it (DescribeFrame), at x(time()): the nearest neighbour
  // in T space from these positions over every pair (O(N^2): a picture), a centre path of one
  // point and no trails
  FrameDescription frame;
  const RegionFrame rf = EvaluateMotion(s.controller.motion, time);
  std::vector<Vec3> T(n);
  for (int i = 0; i < n; ++i) T[i] = rf.A * (x[i] - rf.origin);
  DescribeFrame(sim, time, x, T, nullptr, FitCamera(s.dim, RunBounds(s), width, height), width,
                height, frame);
  frame.centre_path = {frame.region_frame.origin};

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
