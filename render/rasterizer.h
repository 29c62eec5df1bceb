#pragma once
/// Stage two of rendering (as MuJoCo's mjr_render): rasterise a FrameDescription with OpenGL on
/// OSMesa (Mesa's llvmpipe, headless: no display, no GPU). rasterizer.cpp is the only file of
/// regiontrack that includes OSMesa/GL.
///
/// 2D: the region is drawn exactly as { x : every row f_l(A (x - origin) - c_l) <= 0 } by
/// evaluating the rows per pixel in a fragment shader, filled translucent with a ~1.5 px outline
/// taken from the row value over its screen-space gradient (a signed distance in px). Robots are
/// discs of their true radius (at least 2 px) coloured by state; trails fade from old to new;
/// the region's centre path is dashed; a scale bar, a legend and the HUD text sit on top.
/// 3D: perspective camera, a ground grid, robots as lit spheres with soft shadows, trails, and
/// the region as a translucent lit surface triangulated by marching tetrahedra in T space and
/// mapped to the world by A_bar and origin on the GPU (remeshed only when the rows change).
///
/// 2D primitives are anti-aliased in their fragment shaders; 3D adds 4x multisampling for the
/// region's mesh. Premultiplied alpha throughout. One renderer owns one OSMesa context; Render()
/// makes it current on the calling thread, so use one renderer per thread at a time.
///
/// Typical use by an observer (see tests/render/sample_frames.h for a complete frame):
///   const Camera camera = FitCamera(dim, box_over_the_run, 1280, 720);
///   OffscreenRenderer renderer(1280, 720);
///   VideoWriter video("run.mp4", 1280, 720, 30.0);
///   Image image;
///   for (each recorded step) {
///     FrameDescription frame = ...;  // dim, size, hud, region, region_frame, robots, trails,
///     frame.camera = camera;         // centre_path
///     renderer.RenderInto(frame, image);
///     video.Write(image);            // or WritePng(image, "frame_0001.png")
///   }
///   video.Close();
#include <memory>
#include <string>

#include "render/frame.h"
#include "render/image.h"

namespace rt {

class OffscreenRenderer {
 public:
  /// Creates the OSMesa context (OpenGL 3.3 core) and the framebuffers. Throws
  /// std::invalid_argument for a bad size and std::runtime_error naming what failed when
  /// OSMesa or OpenGL cannot be set up.
  OffscreenRenderer(int width, int height);
  ~OffscreenRenderer();
  OffscreenRenderer(OffscreenRenderer&&) noexcept;
  OffscreenRenderer& operator=(OffscreenRenderer&&) noexcept;
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  int width() const;
  int height() const;
  /// "OpenGL <version>, <renderer>" of the context, e.g. "4.5 (Core Profile) Mesa 22.3.6,
  /// llvmpipe (LLVM 15.0.6, 256 bits)".
  std::string GlInfo() const;

  /// Draws one frame. Throws std::invalid_argument when the frame is invalid (ValidateFrame) or
  /// its size differs from the renderer's.
  Image Render(const FrameDescription& frame);
  /// As Render, reusing `out`'s storage (for video).
  void RenderInto(const FrameDescription& frame, Image& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rt
