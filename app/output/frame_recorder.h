#pragma once
/// Off-screen frames of a run: PNG files and/or an H.264 video, at simulated times k / fps.
///
/// Stage one (a plain FrameDescription) is built here from the simulation's data; stage two
/// (OSMesa) is render/. Robot positions at k / fps are interpolated linearly between the two
/// steps around it and the region is evaluated at exactly k / fps, so the frame times do not
/// depend on dt. Only attached when the user asks for frames: a run that does not render pays
/// nothing.
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "app/common/output_writer.h"
#include "app/sim/simulation.h"
#include "render/frame.h"

namespace rt {

class FrameRenderer;
class VideoWriter;
class DirectoryLock;
class AtomicPath;
struct Image;

/// The world box a run's frames are fitted to: the robots' start, and the region and the
/// obstacles at 201 instants over the run (their motions are known in advance).
WorldBox RunBounds(const Scene& scene);

/// One frame's drawing of a simulation, built here for both `run --frames` and Python's
/// rt.render_frame: size, region and obstacles placed at `time` (s), the camera (`fitted`, or
/// orbiting or following as the scene's render.camera says, in 3D), the robots at `positions`
/// (world m) coloured by state and the heads-up line. "Too close" compares the T-space points
/// `T` over the controller's neighbour lists when `neighbours` is given, else over every pair.
/// Leaves trails and centre_path to the caller. Returns the number of robots inside.
int DescribeFrame(const Simulation& sim, double time, std::span<const Vec3> positions,
                  std::span<const Vec3> T, const NeighborList* neighbours, const Camera& fitted,
                  int width, int height, FrameDescription& frame);

struct FrameOptions {
  std::string frames_dir;  ///< write frame_000000.png ... here (empty: none); locked while written
  std::string video_path;  ///< stream to ffmpeg, H.264 yuv420p (empty: none); atomic
  bool frames_dir_locked = false;  ///< the caller already holds frames_dir's lock (it is --out)
  /// the video goes into the run directory (--out): run_directory_files() lists it
  bool video_in_run_dir = false;
  double fps = 30.0;
  int width = 1280, height = 720;
};

class FrameRecorder : public RunObserver {
 public:
  /// Fits the camera to the whole run, loads the OSMesa renderer's module and creates its
  /// context, starts ffmpeg. Throws ModuleError (app/common/module_loader.h) when the module
  /// cannot be loaded, std::runtime_error (no OSMesa, no ffmpeg, unwritable directory) and
  /// OutputLockedError when another process is writing the frames directory, all before the
  /// run starts. Frames and the video go through the one output writer
  /// (app/common/output_writer.h): each PNG is written atomically, the frames directory is
  /// locked while this lives, and ffmpeg encodes the video to a unique temporary that Close()
  /// and Commit() rename into place (a run that fails or is killed leaves no partial video
  /// under its name).
  /// Keeps a reference to `scene`, which must outlive the recorder (a temporary cannot bind).
  FrameRecorder(const Scene& scene, const FrameOptions& options);
  FrameRecorder(Scene&& scene, const FrameOptions& options) = delete;
  ~FrameRecorder() override;
  void OnStep(const Simulation& sim) override;
  /// Closes the video: waits for ffmpeg (checks its exit status) and fsyncs the temporary, not
  /// yet under its name. Throws std::runtime_error naming the video.
  void Close();
  /// Renames the closed video into place (nothing without a video). Throws
  /// std::runtime_error naming it. A run commits it together with its own files, after they are
  /// all on disk (app/cli/main.cpp), so a run that fails to write leaves no video either.
  void Commit();
  /// The run's outputs are committed: the frames stay. Without it, destroying the recorder
  /// (a run that failed, an exception) or a catchable signal (signal_cleanup.h) removes every
  /// frame it wrote, so a failed or stopped run leaves no partial frames behind, in the run
  /// directory or a separate frames directory.
  void KeepFrames();
  /// The files this recorder committed into the run directory (the frames when frames_dir is
  /// --out, the video after Commit() when it lies in --out), for the run's manifest: a run
  /// directory that holds them is still one run's (`regiontrack check`).
  const std::vector<FileDigest>& run_directory_files() const { return run_directory_files_; }

  int frames() const { return frames_; }
  double render_seconds() const { return render_seconds_; }

 private:
  void Render(const Simulation& sim, double time, double weight);

  const Scene& scene_;
  FrameOptions options_;
  Camera camera_;
  std::unique_ptr<FrameRenderer> renderer_;  // OSMesa, from its module (frame_renderer.h)
  // the frames directory's lock and the video's temporary outlive the writer that uses them
  std::unique_ptr<DirectoryLock> frames_lock_;
  std::unique_ptr<AtomicPath> video_file_;
  std::unique_ptr<VideoWriter> video_;
  std::unique_ptr<SignalCleanupChild> ffmpeg_on_signal_;  // killed by SIGINT/TERM/HUP cleanup
  std::unique_ptr<Image> image_;
  std::vector<Vec3> previous_;      // positions at the previous step
  std::vector<Vec3> interpolated_;  // positions at the frame time
  double previous_time_ = -1.0;
  int frames_ = 0;
  double render_seconds_ = 0.0;
  std::vector<FileDigest> run_directory_files_;
  std::optional<FileDigest> video_digest_;  // of the closed video (in --out), until committed
  bool video_closed_ = false;
  std::vector<std::filesystem::path> written_frames_;      // removed unless KeepFrames()
  std::unique_ptr<SignalCleanupFrames> frames_on_signal_;  // and on SIGINT/TERM/HUP
  bool keep_frames_ = false;
  std::vector<std::deque<Vec3>> trails_;
  std::vector<Vec3> centre_path_;
  FrameDescription frame_;
};

}  // namespace rt
