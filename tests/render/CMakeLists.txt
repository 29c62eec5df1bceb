# Tests of render/: the frame description, font, meshes, PNG and video output (no GL), and the
# OSMesa rasteriser (headless: the tests unset DISPLAY), with golden images under golden/.
if(NOT TARGET regiontrack_render)
  return()
endif()

foreach(t frame font mesh png_writer video_writer rasterizer)
  regiontrack_add_test(${t}_test SOURCES ${t}_test.cpp LIBS regiontrack_render)
endforeach()

# Frames per second of the renderer at 1280 x 720 (not a test: run it by hand).
if(REGIONTRACK_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(render_benchmark render_benchmark.cpp)
    target_link_libraries(render_benchmark PRIVATE regiontrack_render benchmark::benchmark
                                                   regiontrack_options)
  endif()
endif()
