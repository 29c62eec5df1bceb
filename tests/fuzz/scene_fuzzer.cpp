// libFuzzer target for the scene loader (tools/fuzz.sh builds and runs it). The input is a
// scene's text; a line "#set key=value" adds an override, so that the fuzzer reaches the
// override path too. Mesh files are read relative to the shipped scenes/. A SceneError is the
// loader saying no, which is fine; anything else (a crash, a sanitizer report, another exception
// escaping, a hang) is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "scenes/scene_loader.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // a small memory budget keeps each input fast: large swarms are refused by the estimate
  setenv("REGIONTRACK_MEMORY_LIMIT", "1.0e9", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  for (size_t begin = 0; begin < text.size();) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    if (text.compare(begin, 5, "#set ") == 0)
      overrides.push_back(text.substr(begin + 5, end - begin - 5));
    begin = end + 1;
  }
  try {
    // named as a scene in the shipped scenes/, so a mesh seed's `file: meshes/rock.obj` is found
    (void)rt::LoadSceneString(text, REGIONTRACK_SOURCE_DIR "/scenes/fuzz.yaml", overrides);
  } catch (const rt::SceneError&) {
  }
  return 0;
}
