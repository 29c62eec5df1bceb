#include "scenes/obj_mesh.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

namespace rt {

TriangleMesh ParseObj(const std::string& text) {
  TriangleMesh mesh;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream words(line);
    std::string tag;
    if (!(words >> tag)) continue;
    if (tag == "v") {
      Vec3 v;
      for (int k = 0; k < 3; ++k) {
        std::string word;
        if (!(words >> word)) throw ObjError(number, "a vertex needs three coordinates");
        const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v[k]);
        if (ec != std::errc() || end != word.data() + word.size() || !std::isfinite(v[k]))
          throw ObjError(number, "'" + word + "' is not a finite number");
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
          throw ObjError(number, "'" + word + "' is not a vertex index");
        const int count = static_cast<int>(mesh.vertices.size());
        const int zero_based = index > 0 ? index - 1 : count + index;
        if (zero_based < 0 || zero_based >= count)
          throw ObjError(number, "vertex index " + std::to_string(index) + " is out of range (" +
                                     std::to_string(count) + " vertices so far)");
        corners.push_back(zero_based);
      }
      if (corners.size() < 3) throw ObjError(number, "a face needs at least three vertices");
      for (size_t k = 1; k + 1 < corners.size(); ++k)
        mesh.faces.push_back({corners[0], corners[k], corners[k + 1]});
    }
  }
  if (mesh.faces.empty()) throw ObjError(0, "has no faces (f lines)");
  return mesh;
}

TriangleMesh ReadObjFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ObjError(0, "cannot open the mesh file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseObj(text.str());
}

}  // namespace rt
