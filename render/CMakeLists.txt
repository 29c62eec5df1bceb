# render/: stage one, a plain frame description (frame.h, no GL); stage two, its OSMesa
# rasteriser; PNG and video output. Knows nothing of YAML, Bullet or the app.
#
# OSMesa is found directly rather than through pkg-config: osmesa.pc also adds -lGL (glvnd),
# whose gl* symbols we do not want in the process. rasterizer.cpp fetches every GL entry point
# with OSMesaGetProcAddress, so only libOSMesa itself is linked.
find_path(REGIONTRACK_OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
find_library(REGIONTRACK_OSMESA_LIBRARY NAMES OSMesa REQUIRED)
find_package(PNG REQUIRED)

# regiontrack_render_frames: everything but the rasteriser (no GL): what the command line links;
# it loads the rasteriser on use (app/output/frame_renderer.h), libOSMesa pulling in libLLVM.
add_library(regiontrack_render_frames STATIC
  font.cpp frame.cpp mesh.cpp png_writer.cpp video_writer.cpp)
target_link_libraries(regiontrack_render_frames PUBLIC regiontrack_core PRIVATE PNG::PNG)
# regiontrack_render: the OSMesa rasteriser (OffscreenRenderer) too
add_library(regiontrack_render STATIC rasterizer.cpp)
target_link_libraries(regiontrack_render
  PUBLIC regiontrack_render_frames
  PRIVATE ${REGIONTRACK_OSMESA_LIBRARY} Threads::Threads)
target_include_directories(regiontrack_render PRIVATE ${REGIONTRACK_OSMESA_INCLUDE_DIR})
