# regiontrack_output: what a run leaves behind: the run directory (CSV, summary.json, resolved
# scene), the verdict text and, when render/ is built, off-screen frames and video.
add_library(regiontrack_output STATIC run_outputs.cpp)
target_link_libraries(regiontrack_output PUBLIC regiontrack_sim
                                         PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
if(TARGET regiontrack_render)
  target_sources(regiontrack_output PRIVATE frame_recorder.cpp)
  target_link_libraries(regiontrack_output PUBLIC regiontrack_render)
  target_compile_definitions(regiontrack_output PUBLIC REGIONTRACK_HAVE_RENDER)
endif()
