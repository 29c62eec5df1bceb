// The one progress line: what it writes, and that a run's line is erased before RunScene
// returns (so the verdict starts on a clean line, not after "ETA 0.2 s").
#include "app/common/progress_line.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "app/output/run_outputs.h"
#include "scenes/scene_loader.h"

namespace rt {
namespace {

/// Everything written to `f` so far.
std::string Contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, f)) > 0;) text.append(buffer, n);
  return text;
}

TEST(ProgressLine, RedrawsInPlaceAndClearsItsLine) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressLine line(true, 0.0, f, true);
    line.Show("12/40 simulations");
    line.Show("13/40");
    line.Clear();
    line.Clear();  // nothing shown: nothing written
  }
  EXPECT_EQ(Contents(f), "\r\033[K12/40 simulations\r\033[K13/40\r\033[K");
  std::fclose(f);
}

TEST(ProgressLine, SilentWhenDisabledOrNotATerminal) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressLine off(false, 0.0, f, true);
    off.Show("x", true);
    ProgressLine file(true, 0.0, f);  // a file is not a terminal
    file.Show("y", true);
    EXPECT_FALSE(file.enabled());
  }
  EXPECT_EQ(Contents(f), "");
  std::fclose(f);
}

TEST(ProgressLine, RespectsItsInterval) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressLine line(true, 3600.0, f, true);
    EXPECT_FALSE(line.Due());
    line.Show("not yet");
    line.Show("forced", true);
  }
  EXPECT_EQ(Contents(f), "\r\033[Kforced\r\033[K");
  std::fclose(f);
}

TEST(ProgressLine, ARunsLineIsErasedBeforeRunSceneReturns) {
  const Scene scene =
      LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/smoke.yaml", {"duration=0.2"});
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  RunProgress progress(scene, true, f, true, 0.0);
  RunScene(scene, {&progress});
  const std::string text = Contents(f);  // the observer still exists: only OnEnd cleared
  ASSERT_GE(text.size(), ProgressLine::kErase.size());
  EXPECT_NE(text.find("ETA"), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - ProgressLine::kErase.size()), ProgressLine::kErase) << text;
  std::fclose(f);
}

}  // namespace
}  // namespace rt
