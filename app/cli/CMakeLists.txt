# regiontrack: the command line (run, validate, batch). Parses options and wires the parts.
# The built-in copy of scenes/paper2d.yaml (`regiontrack run` with no scene):
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/paper2d.yaml)
file(READ ${PROJECT_SOURCE_DIR}/scenes/paper2d.yaml PAPER2D_YAML)
configure_file(embedded_scenes.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/app/cli/embedded_scenes.h @ONLY)

add_executable(regiontrack main.cpp)
target_include_directories(regiontrack PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(regiontrack PRIVATE regiontrack_study regiontrack_output CLI11::CLI11 fmt::fmt)
# build/app/regiontrack, the path the README, the tools and the users' scripts name
set_target_properties(regiontrack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)
# the modules it loads on use (app/common/module_loader.h), built with it
foreach(module regiontrack_osmesa regiontrack_mpi)
  if(TARGET ${module})
    add_dependencies(regiontrack ${module})
  endif()
endforeach()
