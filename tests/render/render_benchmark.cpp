// Frames per second of the OSMesa renderer at 1280 x 720: 49 robots with 240-point trails,
// the region, its centre path, HUD, legend and scale bar, in 2D and in 3D. Not a test.
//   build-render/tests/render/render_benchmark
// REGIONTRACK_BENCHMARK_PNG_DIR=<dir> also writes the benchmarked frames as PNGs there.
//
// llvmpipe renders on worker threads, so besides wall-clock fps this reports cpu_ms: process
// CPU time per frame summed over all threads, which depends far less on what else the machine
// is running (on an idle machine with N cores, fps is at most about N * 1000 / cpu_ms).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "render/png_writer.h"
#include "render/rasterizer.h"
#include "tests/render/sample_frames.h"

namespace rt {
namespace {

constexpr int kWidth = 1280, kHeight = 720;

double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

OffscreenRenderer& Renderer() {
  static OffscreenRenderer renderer = [] {
    unsetenv("DISPLAY");  // headless: OSMesa needs no display
    return OffscreenRenderer(kWidth, kHeight);
  }();
  return renderer;
}

void RenderLoop(benchmark::State& state, int dim, bool trails) {
  FrameDescription frame = sample::SampleFrame(dim, kWidth, kHeight);
  if (!trails) frame.trails.clear();
  OffscreenRenderer& renderer = Renderer();
  Image image;
  renderer.RenderInto(frame, image);  // warm up: shader JIT and the 3D region mesh
  if (const char* dir = std::getenv("REGIONTRACK_BENCHMARK_PNG_DIR"))
    WritePng(image, std::string(dir) + "/render_" + std::to_string(dim) + "d" +
                        (trails ? "" : "_no_trails") + ".png");
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    renderer.RenderInto(frame, image);
    benchmark::DoNotOptimize(image.rgba.data());
  }
  const double cpu = ProcessCpuSeconds() - cpu_start;
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["cpu_ms"] = 1e3 * cpu / static_cast<double>(state.iterations());
  state.SetLabel(renderer.GlInfo());
}

void BM_Render2D(benchmark::State& state) { RenderLoop(state, 2, true); }
void BM_Render2DNoTrails(benchmark::State& state) { RenderLoop(state, 2, false); }
void BM_Render3D(benchmark::State& state) { RenderLoop(state, 3, true); }
void BM_Render3DNoTrails(benchmark::State& state) { RenderLoop(state, 3, false); }

BENCHMARK(BM_Render2D)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render2DNoTrails)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render3D)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render3DNoTrails)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace rt

BENCHMARK_MAIN();
