#include "app/output/frame_recorder.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <unistd.h>

#include "app/common/output_writer.h"
#include "app/output/frame_renderer.h"
#include "core/region_metrics.h"
#include "render/image.h"
#include "render/png_writer.h"
#include "render/video_writer.h"

namespace rt {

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
    for (const Obstacle& o : scene.controller.obstacles.obstacles)
      box.Extend(ObstacleWorldBox(o, t));
  }
  if (scene.dim == 2) box.min.z() = box.max.z() = 0.0;
  return box;
}

int DescribeFrame(const Simulation& sim, double time, std::span<const Vec3> positions,
                  std::span<const Vec3> T, const NeighborList* neighbours, const Camera& fitted,
                  int width, int height, FrameDescription& frame) {
  const Scene& s = sim.scene();
  const int n = s.n_robots();
  frame.dim = s.dim;
  frame.width = width;
  frame.height = height;
  frame.time = time;
  frame.region = s.controller.region;
  frame.region_frame = EvaluateMotion(s.controller.motion, time);
  const RegionFrame& rf = frame.region_frame;
  const auto& obstacles = s.controller.obstacles.obstacles;
  frame.obstacles.resize(obstacles.size());
  for (size_t k = 0; k < obstacles.size(); ++k)
    frame.obstacles[k] = PlaceObstacle(obstacles[k], time);

  // camera: fixed, orbiting the run's box, or following the region's centre (3D)
  frame.camera = fitted;
  if (s.dim == 3 && s.render.camera != "fixed") {
    const Vec3 offset = fitted.eye - fitted.target;
    if (s.render.camera == "orbit") {
      const double angle = 2.0 * std::numbers::pi * time / s.render.orbit_period;
      const Eigen::AngleAxisd turn(angle, Vec3::UnitZ());
      frame.camera.eye = fitted.target + turn * offset;
    } else {  // follow
      frame.camera.target = rf.origin;
      frame.camera.eye = rf.origin + offset;
    }
  }

  // robots, coloured by state
  const double r_safe = s.controller.gains.front().r, R = s.controller.gains.front().R;
  const double close = r_safe + 0.1 * (R - r_safe);  // in the steep part of the barrier
  frame.robots.resize(n);
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    if (neighbours) {
      for (const int j : neighbours->Of(i)) nearest = std::min(nearest, (T[i] - T[j]).norm());
    } else {
      for (int j = 0; j < n; ++j)
        if (j != i) nearest = std::min(nearest, (T[i] - T[j]).norm());
    }
    const bool in =
        RegionWorldDistance(s.controller.region, rf, positions[i]) <= s.inside_tolerance;
    inside += in;
    FrameRobot& robot = frame.robots[i];
    robot.position = positions[i];
    robot.radius = s.robots[i].radius;
    robot.state = nearest < close ? FrameRobot::State::kTooClose
                  : in            ? FrameRobot::State::kInside
                                  : FrameRobot::State::kOutside;
  }
  const StepMetrics& m = sim.metrics();
  frame.hud = fmt::format(
      "t = {:6.2f} s   {}   max |tau| = {:.3g} N   inside {}/{}   min sep T {:.3f} (r {})", time,
      ControllerName(s.controller.kind), m.max_tau, inside, n, m.min_sep_T, r_safe);
  return inside;
}

namespace {

/// ffmpeg encoding into a unique temporary next to --video (created into `file`), which
/// FrameRecorder::Commit() renames into place.
std::unique_ptr<VideoWriter> StartVideo(const FrameOptions& options,
                                        std::unique_ptr<AtomicPath>& file) {
  file = std::make_unique<AtomicPath>(options.video_path);
  try {
    return std::make_unique<VideoWriter>(file->temp_path().string(), options.width, options.height,
                                         options.fps);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("cannot write the video " + options.video_path + ": " + e.what());
  }
}

}  // namespace

FrameRecorder::FrameRecorder(const Scene& scene, const FrameOptions& options)
    : scene_(scene), options_(options) {
  if (!(options_.fps > 0.0)) throw std::runtime_error("--fps must be positive");
  if (options_.width < 16 || options_.height < 16)
    throw std::runtime_error("--size must be at least 16x16");
  // creates and locks the directory: a second run writing the same frames is refused
  if (!options_.frames_dir.empty() && !options_.frames_dir_locked)
    frames_lock_ = std::make_unique<DirectoryLock>(options_.frames_dir);
  if (!options_.frames_dir.empty())
    frames_on_signal_ = std::make_unique<SignalCleanupFrames>(options_.frames_dir.c_str());
  camera_ = FitCamera(scene.dim, RunBounds(scene), options_.width, options_.height);
  renderer_ = LoadFrameRenderer(options_.width, options_.height);
  if (!options_.video_path.empty()) {
    video_ = StartVideo(options_, video_file_);
    ffmpeg_on_signal_ = std::make_unique<SignalCleanupChild>(video_->pid());
  }
  image_ = std::make_unique<Image>();
  trails_.resize(scene.n_robots());
}

void FrameRecorder::KeepFrames() {
  keep_frames_ = true;
  frames_on_signal_.reset();
}

FrameRecorder::~FrameRecorder() {
  if (keep_frames_) return;
  for (const std::filesystem::path& frame : written_frames_) ::unlink(frame.c_str());
}

void FrameRecorder::OnStep(const Simulation& sim) {
  const double t = sim.metrics().time;
  const auto& x = sim.positions();
  // every frame time k / fps in (previous step, this step]
  for (;;) {
    const double frame_time = frames_ / options_.fps;
    if (frame_time > t + 1e-12) break;
    const double span = t - previous_time_;
    const double weight = previous_time_ < 0.0 || span <= 0.0
                              ? 1.0
                              : std::clamp((frame_time - previous_time_) / span, 0.0, 1.0);
    Render(sim, frame_time, weight);
  }
  previous_ = x;
  previous_time_ = t;
}

void FrameRecorder::Render(const Simulation& sim, double time, double weight) {
  const auto start = std::chrono::steady_clock::now();
  const Scene& s = scene_;
  const ControllerData& c = sim.controller();
  const auto& x = sim.positions();
  const int n = s.n_robots();

  // robots at the frame time: between the two steps around it
  interpolated_.resize(n);
  for (int i = 0; i < n; ++i)
    interpolated_[i] =
        previous_.empty() ? x[i] : Vec3((1.0 - weight) * previous_[i] + weight * x[i]);
  DescribeFrame(sim, time, interpolated_, c.T, &c.neighbors, camera_, options_.width,
                options_.height, frame_);

  const size_t trail_points = static_cast<size_t>(s.render.trail_seconds * options_.fps) + 1;
  for (int i = 0; i < n; ++i) {
    std::deque<Vec3>& trail = trails_[i];
    trail.push_back(interpolated_[i]);
    while (trail.size() > trail_points) trail.pop_front();
  }
  frame_.trails.resize(n);
  for (int i = 0; i < n; ++i) frame_.trails[i].assign(trails_[i].begin(), trails_[i].end());
  centre_path_.push_back(frame_.region_frame.origin);
  frame_.centre_path = centre_path_;

  renderer_->RenderInto(frame_, *image_);
  if (!options_.frames_dir.empty()) {
    const std::filesystem::path path =
        std::filesystem::path(options_.frames_dir) / fmt::format("frame_{:06d}.png", frames_);
    FileDigest written = WriteFileAtomically(path, EncodePng(*image_));
    written_frames_.push_back(path);
    frames_on_signal_->Written(static_cast<long>(written_frames_.size()));
    if (options_.frames_dir_locked) run_directory_files_.push_back(std::move(written));
  }
  if (video_) video_->Write(*image_);
  ++frames_;
  render_seconds_ +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void FrameRecorder::Close() {
  if (!video_ || video_closed_) return;
  ffmpeg_on_signal_.reset();  // before ffmpeg is waited for
  try {
    video_->Close();
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("cannot write the video " + options_.video_path + ": " + e.what());
  }
  video_file_->Sync();
  if (options_.video_in_run_dir) {
    // its digest now, under its final name (the bytes do not change with the rename)
    FileDigest digest = DigestFile(video_file_->temp_path());
    digest.name = video_file_->final_path().filename().string();
    video_digest_ = std::move(digest);
  }
  video_closed_ = true;
}

void FrameRecorder::Commit() {
  if (!video_) return;
  if (!video_closed_) throw std::logic_error("FrameRecorder::Commit before Close");
  video_file_->Commit();
  if (video_digest_) {
    run_directory_files_.push_back(std::move(*video_digest_));
    video_digest_.reset();
  }
}

}  // namespace rt
