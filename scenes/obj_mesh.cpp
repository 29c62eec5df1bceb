#include "scenes/obj_mesh.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <system_error>
#include <utility>
#include <vector>

#include "scenes/message_text.h"

namespace rt {
namespace {

std::string Quoted(const std::string& word) {
  // appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on "'" + std::string
  std::string text = "'";
  text += EscapeForMessage(word);
  text += '\'';
  return text;
}

/// errno as text (std::strerror is not thread-safe).
std::string ErrnoText() { return std::error_code(errno, std::generic_category()).message(); }

std::string FileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

/// Closes a file descriptor on every path out.
struct FileDescriptor {
  int fd = -1;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

ObjFaceLimitError::ObjFaceLimitError(int line_in, size_t max_faces_in, size_t faces_in)
    : ObjError(line_in, "has " + std::to_string(faces_in) + " triangles, more than " +
                            std::to_string(max_faces_in)),
      max_faces(max_faces_in),
      faces(faces_in) {}

TriangleMesh ParseObj(const std::string& text, size_t max_faces, std::vector<int>* face_lines) {
  TriangleMesh mesh;
  std::vector<int> lines;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  int limit_line = 0;  // past max_faces: the line, and from there triangles are only counted
  size_t counted = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream words(line);
    std::string tag;
    if (!(words >> tag)) continue;
    if (limit_line > 0) {
      size_t corners = 0;
      for (std::string word; tag == "f" && words >> word;) ++corners;
      counted += corners > 2 ? corners - 2 : 0;
      continue;
    }
    if (tag == "v") {
      Vec3 v;
      for (int k = 0; k < 3; ++k) {
        std::string word;
        if (!(words >> word)) throw ObjError(number, "a vertex needs three coordinates");
        const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v[k]);
        if (ec != std::errc() || end != word.data() + word.size() || !std::isfinite(v[k]))
          throw ObjError(number, Quoted(word) + " is not a finite number");
      }
      mesh.vertices.push_back(v);
    } else if (tag == "f") {
      std::vector<int> corners;
      std::string word;
      while (words >> word) {
        const std::string first = word.substr(0, word.find('/'));
        int index = 0;
        const auto [end, ec] = std::from_chars(first.data(), first.data() + first.size(), index);
        if (ec != std::errc() || end != first.data() + first.size() || index == 0)
          throw ObjError(number, Quoted(word) + " is not a vertex index");
        const int count = static_cast<int>(mesh.vertices.size());
        const int zero_based = index > 0 ? index - 1 : count + index;
        if (zero_based < 0 || zero_based >= count)
          throw ObjError(number, "vertex index " + std::to_string(index) + " is out of range (" +
                                     std::to_string(count) + " vertices so far)");
        corners.push_back(zero_based);
      }
      if (corners.size() < 3) throw ObjError(number, "a face needs at least three vertices");
      if (corners.size() - 2 > max_faces - mesh.faces.size()) {
        limit_line = number;
        counted = mesh.faces.size() + corners.size() - 2;
        mesh = TriangleMesh();  // counted from here, not stored
        lines.clear();
        continue;
      }
      for (size_t k = 1; k + 1 < corners.size(); ++k) {
        mesh.faces.push_back({corners[0], corners[k], corners[k + 1]});
        lines.push_back(number);
      }
    }
  }
  if (limit_line > 0) throw ObjFaceLimitError(limit_line, max_faces, counted);
  if (mesh.faces.empty()) throw ObjError(0, "has no faces (f lines)");
  if (face_lines) *face_lines = std::move(lines);
  return mesh;
}

TriangleMesh ReadObjFile(const std::string& path, size_t max_faces, std::vector<int>* face_lines) {
  const std::string name = Quoted(path);
  if (path.find('\0') != std::string::npos)  // open() would read a shorter name
    throw ObjError(0, "the mesh file name " + name + " contains a NUL byte");
  // non-blocking: opening a FIFO for reading waits for a writer otherwise; fstat after open
  // checks the file that was opened, not one found at the path earlier
  FileDescriptor file{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY)};
  if (file.fd < 0) throw ObjError(0, "cannot open the mesh file " + name + ": " + ErrnoText());
  struct stat info {};
  if (::fstat(file.fd, &info) != 0)
    throw ObjError(0, "cannot read the mesh file " + name + ": " + ErrnoText());
  if (!S_ISREG(info.st_mode))
    throw ObjError(
        0, "the mesh file " + name + " is " + FileKind(info.st_mode) + ", not a regular file");
  const std::string limit = std::to_string(kMaxObjFileBytes >> 20) + " MB";
  if (static_cast<uintmax_t>(info.st_size) > kMaxObjFileBytes)
    throw ObjError(0, "the mesh file " + name + " is larger than " + limit);
  // read to the end, never past the limit: a file may grow while it is read, and some (in
  // /proc) report size 0
  std::string text;
  text.reserve(static_cast<size_t>(info.st_size));
  std::vector<char> chunk(size_t{1} << 16);
  while (true) {
    const ssize_t got = ::read(file.fd, chunk.data(), chunk.size());
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw ObjError(0, "cannot read the mesh file " + name + ": " + ErrnoText());
    if (got == 0) break;
    if (static_cast<size_t>(got) > kMaxObjFileBytes - text.size())
      throw ObjError(0, "the mesh file " + name + " is larger than " + limit);
    text.append(chunk.data(), static_cast<size_t>(got));
  }
  return ParseObj(text, max_faces, face_lines);
}

}  // namespace rt
