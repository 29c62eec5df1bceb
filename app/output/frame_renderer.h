#pragma once
/// Stage two of a frame behind an interface with no GL types: the OSMesa rasteriser lives in
/// the module regiontrack_osmesa.so (app/output/osmesa_module.cpp), loaded the first time a run
/// renders (app/common/module_loader.h), so a process that does not render never maps libOSMesa
/// and libLLVM.
#include <cstddef>
#include <memory>

#include "render/frame.h"
#include "render/image.h"

namespace rt {

class FrameRenderer {
 public:
  virtual ~FrameRenderer() = default;
  /// Draws one frame into `out` (render/rasterizer.h, OffscreenRenderer::RenderInto).
  virtual void RenderInto(const FrameDescription& frame, Image& out) = 0;
};

/// The module's one export: a renderer of width x height, or null with the reason in `error`
/// (at most error_size bytes, NUL-terminated).
using CreateFrameRendererFn = FrameRenderer* (*)(int width, int height, char* error,
                                                 std::size_t error_size);
inline constexpr const char* kFrameRendererModule = "regiontrack_osmesa.so";
inline constexpr const char* kFrameRendererFactory = "regiontrack_create_frame_renderer";

/// An OSMesa renderer from the module. Throws ModuleError when the module cannot be loaded and
/// std::runtime_error when the renderer cannot be created (OSMesa, OpenGL), as
/// OffscreenRenderer's constructor.
std::unique_ptr<FrameRenderer> LoadFrameRenderer(int width, int height);

}  // namespace rt
