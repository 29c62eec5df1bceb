// libFuzzer target for the study loader (tools/fuzz.sh builds and runs it). The input is a
// study's text; a relative `base` is relative to the repository's scenes/ directory, so the
// seed corpus can name the shipped scenes. A SceneError is the loader saying no, which is
// fine; anything else (a crash, a sanitizer report, another exception escaping) is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "scenes/scene_loader.h"
#include "scenes/study_loader.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  setenv("REGIONTRACK_MEMORY_LIMIT", "1.0e9", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)rt::LoadStudyString(text, "fuzz.yaml", REGIONTRACK_SOURCE_DIR "/scenes");
  } catch (const rt::SceneError&) {
  }
  return 0;
}
