# app/: wires scenes, physics and render into the command line.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)

# the built-in copy of scenes/paper2d.yaml (regiontrack run with no scene)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/paper2d.yaml)
file(READ ${PROJECT_SOURCE_DIR}/scenes/paper2d.yaml PAPER2D_YAML)
configure_file(embedded_scenes.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/app/embedded_scenes.h @ONLY)

add_library(regiontrack_app STATIC simulation.cpp run_outputs.cpp scene_checks.cpp)
target_link_libraries(regiontrack_app PUBLIC regiontrack_core regiontrack_physics regiontrack_scenes
                                      PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
target_include_directories(regiontrack_app PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)

add_executable(regiontrack main.cpp)
target_link_libraries(regiontrack PRIVATE regiontrack_app CLI11::CLI11 fmt::fmt)
