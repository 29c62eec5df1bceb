# regiontrack_output: what a run leaves behind: the run directory (CSV, summary.json, resolved
# scene), the verdict text and, when render/ is built, off-screen frames and video.
add_library(regiontrack_output STATIC run_outputs.cpp csv_text.cpp)
target_link_libraries(regiontrack_output PUBLIC regiontrack_sim
                                         PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
if(TARGET regiontrack_render)
  # frames without linking OSMesa: the rasteriser is the module regiontrack_osmesa.so, loaded
  # when a run renders (frame_renderer.h)
  target_sources(regiontrack_output PRIVATE frame_recorder.cpp frame_renderer.cpp)
  target_link_libraries(regiontrack_output PUBLIC regiontrack_render_frames)
  target_compile_definitions(regiontrack_output PUBLIC REGIONTRACK_HAVE_RENDER)
  set_property(TARGET regiontrack_core regiontrack_render_frames regiontrack_render
               PROPERTY POSITION_INDEPENDENT_CODE ON)  # linked into a shared object
  regiontrack_add_module(regiontrack_osmesa SOURCES osmesa_module.cpp LIBS regiontrack_render)
endif()
