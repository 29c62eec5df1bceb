#pragma once
/// Wavefront OBJ meshes for mesh obstacles: `v x y z` and `f a b c ...` lines (polygons are
/// fanned into triangles, `a/b/c` index forms and negative indices accepted, every other line
/// ignored).
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/triangle_mesh.h"

namespace rt {

/// Largest OBJ file ReadObjFile reads (bytes): about 6 million faces, ~17 GB at run time.
constexpr size_t kMaxObjFileBytes = size_t{256} << 20;

/// A malformed OBJ file; `line` is 1-based (0 when the file cannot be opened). The message
/// quotes the file's bytes escaped (EscapeForMessage, scenes/message_text.h).
class ObjError : public std::runtime_error {
 public:
  ObjError(int line_in, const std::string& message) : std::runtime_error(message), line(line_in) {}
  int line = 0;
};

/// An OBJ file with more triangles than the caller's `max_faces`: `faces` of them (counted to
/// the end of the file, not stored); `line` is where the limit was passed.
class ObjFaceLimitError : public ObjError {
 public:
  ObjFaceLimitError(int line_in, size_t max_faces_in, size_t faces_in);
  size_t max_faces = 0;
  size_t faces = 0;
};

/// Reads the mesh at `path`: a regular file (a FIFO, device or directory is refused without
/// blocking) of at most kMaxObjFileBytes, with at most `max_faces` triangles. `face_lines`,
/// when given, receives each triangle's 1-based `f` line. Throws ObjError (ObjFaceLimitError
/// past max_faces).
TriangleMesh ReadObjFile(const std::string& path,
                         size_t max_faces = std::numeric_limits<size_t>::max(),
                         std::vector<int>* face_lines = nullptr);

/// Parses OBJ text, as ReadObjFile. Throws ObjError (ObjFaceLimitError past max_faces).
TriangleMesh ParseObj(const std::string& text,
                      size_t max_faces = std::numeric_limits<size_t>::max(),
                      std::vector<int>* face_lines = nullptr);

}  // namespace rt
