#pragma once
/// Wavefront OBJ meshes for mesh obstacles: `v x y z` and `f a b c ...` lines (polygons are
/// fanned into triangles, `a/b/c` index forms and negative indices accepted, every other line
/// ignored).
#include <stdexcept>
#include <string>

#include "core/triangle_mesh.h"

namespace rt {

/// A malformed OBJ file; `line` is 1-based (0 when the file cannot be opened).
class ObjError : public std::runtime_error {
 public:
  ObjError(int line_in, const std::string& message) : std::runtime_error(message), line(line_in) {}
  int line = 0;
};

/// Reads the mesh at `path`. Throws ObjError.
TriangleMesh ReadObjFile(const std::string& path);

/// Parses OBJ text. Throws ObjError.
TriangleMesh ParseObj(const std::string& text);

}  // namespace rt
