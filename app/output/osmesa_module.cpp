// regiontrack_osmesa.so: render/'s OSMesa rasteriser behind app/output/frame_renderer.h, loaded
// by the command line only when a run renders. Exports nothing but the factory.
#include <cstdio>
#include <exception>
#include <type_traits>

#include "app/output/frame_renderer.h"
#include "render/rasterizer.h"

namespace rt {
namespace {

class OsmesaFrameRenderer : public FrameRenderer {
 public:
  OsmesaFrameRenderer(int width, int height) : renderer_(width, height) {}
  void RenderInto(const FrameDescription& frame, Image& out) override {
    renderer_.RenderInto(frame, out);
  }

 private:
  OffscreenRenderer renderer_;
};

}  // namespace
}  // namespace rt

extern "C" __attribute__((visibility("default"))) rt::FrameRenderer*
regiontrack_create_frame_renderer(int width, int height, char* error, std::size_t error_size) {
  try {
    return new rt::OsmesaFrameRenderer(width, height);
  } catch (const std::exception& e) {
    std::snprintf(error, error_size, "%s", e.what());
  } catch (...) {
    std::snprintf(error, error_size, "%s", "the OSMesa renderer could not be created");
  }
  return nullptr;
}

static_assert(
    std::is_same_v<decltype(&regiontrack_create_frame_renderer), rt::CreateFrameRendererFn>,
    "the factory must match what LoadFrameRenderer calls");
