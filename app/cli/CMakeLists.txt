# regiontrack: the command line (run, validate, batch). Parses options and wires the parts.
# The built-in copy of scenes/paper2d.yaml (`regiontrack run` with no scene):
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/paper2d.yaml)
file(READ ${PROJECT_SOURCE_DIR}/scenes/paper2d.yaml PAPER2D_YAML)
configure_file(embedded_scenes.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/app/cli/embedded_scenes.h @ONLY)

add_executable(regiontrack main.cpp)
target_include_directories(regiontrack PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(regiontrack PRIVATE regiontrack_study regiontrack_output CLI11::CLI11 fmt::fmt
                                         )
