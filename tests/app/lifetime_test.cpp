// No object keeps a reference to a temporary scene: the observers that hold `const Scene&`
// refuse an rvalue at compile time, and Simulation owns a copy (simulation_test.cpp runs one
// built from a temporary).
#include <gtest/gtest.h>

#include <filesystem>
#include <type_traits>

#include "app/output/run_outputs.h"
#include "app/sim/simulation.h"
#ifdef REGIONTRACK_HAVE_RENDER
#include "app/output/frame_recorder.h"
#endif

namespace rt {
namespace {

static_assert(std::is_constructible_v<RunRecorder, std::filesystem::path, const Scene&, bool>);
static_assert(!std::is_constructible_v<RunRecorder, std::filesystem::path, Scene&&, bool>,
              "RunRecorder(dir, LoadSceneFile(...), ...) would dangle");
static_assert(!std::is_constructible_v<RunRecorder, std::filesystem::path, Scene, bool>);
static_assert(std::is_constructible_v<RunProgress, const Scene&, bool>);
#ifdef REGIONTRACK_HAVE_RENDER
static_assert(std::is_constructible_v<FrameRecorder, const Scene&, const FrameOptions&>);
static_assert(!std::is_constructible_v<FrameRecorder, Scene&&, const FrameOptions&>,
              "FrameRecorder(LoadSceneFile(...), ...) would dangle");
#endif
// Simulation and RunProgress copy what they need: a temporary is safe
static_assert(std::is_constructible_v<Simulation, Scene&&>);
static_assert(!std::is_copy_constructible_v<Simulation>);

TEST(Lifetimes, CheckedAtCompileTime) { SUCCEED() << "the static_asserts above compiled"; }

}  // namespace
}  // namespace rt
