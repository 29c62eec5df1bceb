# app/: wires scenes, physics and render into a closed loop, its outputs, studies and the command line.
# One folder per part, each one CMake target; dependencies point one way:
#   cli -> {study, output} -> sim -> common, and sim -> {core, physics, scenes}.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)

# Optional parts loaded with dlopen only when used (app/common/module_loader.h): MODULE libraries
# next to the executable in the build tree (build/app/) and in P/lib/regiontrack installed.
set(REGIONTRACK_MODULE_OUTPUT_DIR ${PROJECT_BINARY_DIR}/app)
set(REGIONTRACK_MODULE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/regiontrack CACHE INTERNAL "modules")
file(RELATIVE_PATH REGIONTRACK_MODULE_DIR_FROM_BIN ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${REGIONTRACK_MODULE_INSTALL_DIR})
# regiontrack_add_module(NAME SOURCES... LIBS...): NAME.so exporting only its extern "C" factory
function(regiontrack_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_library(${name} MODULE ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} regiontrack_options)
  set_target_properties(${name} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                                           VISIBILITY_INLINES_HIDDEN ON
                                           LIBRARY_OUTPUT_DIRECTORY ${REGIONTRACK_MODULE_OUTPUT_DIR})
  # the static libraries' symbols stay inside the module; every symbol resolved at link time
  # (not with sanitizers, whose runtime may be the executable's)
  target_link_options(${name} PRIVATE -Wl,--exclude-libs,ALL)
  if(NOT REGIONTRACK_SANITIZE AND NOT REGIONTRACK_SANITIZE_THREAD)
    target_link_options(${name} PRIVATE -Wl,--no-undefined)
  endif()
  install(TARGETS ${name} LIBRARY DESTINATION ${REGIONTRACK_MODULE_INSTALL_DIR})
endfunction()

add_subdirectory(common)  # regiontrack_common: the mechanisms every command shares
add_subdirectory(sim)     # regiontrack_sim: the closed loop (simulation, run, checks)
add_subdirectory(output)  # regiontrack_output: a run directory, frames and video
add_subdirectory(study)   # regiontrack_study: Monte-Carlo studies (threads, MPI, journal)
add_subdirectory(cli)     # regiontrack: the command line, a thin wiring layer
add_subdirectory(python)  # the Python module `regiontrack` (pybind11; skipped without it)
