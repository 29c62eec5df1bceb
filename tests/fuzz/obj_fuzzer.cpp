// libFuzzer target for the Wavefront OBJ parser (tools/fuzz.sh builds and runs it). The input is
// a mesh file's text. An ObjError is the parser saying no, which is fine; anything else (a crash,
// a sanitizer report, another exception escaping, a hang) is a bug. In a mesh it accepts every
// face's vertices exist and are finite; the closedness check then runs on it too.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "scenes/obj_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const rt::TriangleMesh mesh = rt::ParseObj(text);
    for (const auto& face : mesh.faces)
      for (const int v : face)
        if (v < 0 || static_cast<size_t>(v) >= mesh.vertices.size()) std::abort();
    for (const auto& v : mesh.vertices)
      if (!v.allFinite()) std::abort();
    (void)rt::CheckClosed(mesh);
  } catch (const rt::ObjError&) {
  }
  return 0;
}
