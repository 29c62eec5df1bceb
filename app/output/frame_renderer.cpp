#include "app/output/frame_renderer.h"

#include <stdexcept>
#include <string>

#include "app/common/module_loader.h"

namespace rt {

std::unique_ptr<FrameRenderer> LoadFrameRenderer(int width, int height) {
  const auto create = reinterpret_cast<CreateFrameRendererFn>(
      LoadModuleSymbol(kFrameRendererModule, kFrameRendererFactory, false, "the OSMesa renderer"));
  char error[1024] = "";
  std::unique_ptr<FrameRenderer> renderer(create(width, height, error, sizeof error));
  if (!renderer) throw std::runtime_error(error);
  return renderer;
}

}  // namespace rt
