cmake_minimum_required(VERSION 3.25)
project(regiontrack VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Options only when regiontrack is the top-level project (as Box2D does).
if(PROJECT_IS_TOP_LEVEL)
  option(REGIONTRACK_WARNINGS_AS_ERRORS "Treat warnings as errors" OFF)
  option(REGIONTRACK_SANITIZE "Build with ASan and UBSan" OFF)
  option(REGIONTRACK_SANITIZE_THREAD "Build with TSan (the threaded and batch tests)" OFF)
  option(REGIONTRACK_BUILD_TESTS "Build the GoogleTest suite" ON)
  option(REGIONTRACK_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
  option(REGIONTRACK_BUILD_RENDER "Build the OSMesa renderer" ON)
  option(REGIONTRACK_BUILD_FUZZERS "Build the libFuzzer targets (clang; tests/fuzz, tools/fuzz.sh)" OFF)
endif()

# One interface target carries our warnings and floating-point flags.
add_library(regiontrack_options INTERFACE)
target_compile_options(regiontrack_options INTERFACE -Wall -Wextra -Wpedantic -ffp-contract=off)
if(REGIONTRACK_WARNINGS_AS_ERRORS)
  target_compile_options(regiontrack_options INTERFACE -Werror)
endif()
if(REGIONTRACK_SANITIZE)
  target_compile_options(regiontrack_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(regiontrack_options INTERFACE -fsanitize=address,undefined)
endif()
if(REGIONTRACK_SANITIZE_THREAD)
  target_compile_options(regiontrack_options INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(regiontrack_options INTERFACE -fsanitize=thread)
endif()
if(REGIONTRACK_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "REGIONTRACK_BUILD_FUZZERS needs clang (libFuzzer): the preset `fuzz`")
  endif()
  # coverage for every object the fuzzers link; an undefined behaviour stops the input
  target_compile_options(regiontrack_options INTERFACE -fsanitize=fuzzer-no-link
                                                       -fno-sanitize-recover=undefined)
endif()
target_include_directories(regiontrack_options INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(regiontrack_options INTERFACE REGIONTRACK_VERSION="${PROJECT_VERSION}")

# before the subdirectories: their install rules use CMAKE_INSTALL_LIBDIR and friends
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(physics)
add_subdirectory(scenes)
if(REGIONTRACK_BUILD_RENDER)
  add_subdirectory(render)
endif()
add_subdirectory(app)

if(REGIONTRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(REGIONTRACK_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# --- Installation: `cmake --install build --prefix P` -------------------------------------------
# P/bin/regiontrack; P/lib/libregiontrack_*.a; the public headers under P/include with their
# source paths (#include "core/controller.h", "app/sim/simulation.h"); the shipped scenes under
# P/share/regiontrack/scenes; and the CMake package regiontrack (P/lib/cmake/regiontrack):
# find_package(regiontrack) gives regiontrack::core, ::physics, ::scenes, ::render, ::common,
# ::sim, ::output, ::study. Consumers get the include directory and -ffp-contract=off (the
# determinism flag, for the inline code of our headers), never our warnings, -Werror,
# sanitizers or build-tree paths.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
foreach(property INTERFACE_COMPILE_OPTIONS INTERFACE_LINK_OPTIONS INTERFACE_INCLUDE_DIRECTORIES
                 INTERFACE_COMPILE_DEFINITIONS)
  get_target_property(build_only regiontrack_options ${property})
  if(build_only)
    set_property(TARGET regiontrack_options PROPERTY ${property} "$<BUILD_INTERFACE:${build_only}>")
  endif()
endforeach()
target_include_directories(regiontrack_options INTERFACE
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(regiontrack_options INTERFACE $<INSTALL_INTERFACE:-ffp-contract=off>)
set_target_properties(regiontrack_options PROPERTIES EXPORT_NAME options)

set(REGIONTRACK_INSTALL_LIBS regiontrack_core regiontrack_physics regiontrack_scenes
                             regiontrack_common regiontrack_sim regiontrack_output regiontrack_study)
if(TARGET regiontrack_render)
  list(APPEND REGIONTRACK_INSTALL_LIBS regiontrack_render_frames regiontrack_render)
endif()
foreach(lib ${REGIONTRACK_INSTALL_LIBS})
  string(REPLACE "regiontrack_" "" short ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${short})
  add_library(regiontrack::${short} ALIAS ${lib})  # the same names inside this build
endforeach()
install(TARGETS regiontrack_options ${REGIONTRACK_INSTALL_LIBS} EXPORT regiontrackTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS regiontrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir core physics scenes render app/common app/sim app/output app/study)
  # the headers of each folder itself (its data subfolders, scenes/meshes, hold none)
  file(GLOB headers ${PROJECT_SOURCE_DIR}/${dir}/*.h)
  list(FILTER headers EXCLUDE REGEX "/fcl_sphere_object\\.h$")  # internal to physics/: includes FCL
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${dir})
endforeach()
# every file a shipped scene reads: the scenes, the studies, and the meshes they name
install(DIRECTORY scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/regiontrack/scenes
        FILES_MATCHING PATTERN "*.yaml" PATTERN "*.md" PATTERN "*.obj")
install(EXPORT regiontrackTargets NAMESPACE regiontrack::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/regiontrack)
set(REGIONTRACK_CONFIG_HAVE_RENDER 0)
set(REGIONTRACK_CONFIG_HAVE_MPI 0)
if(TARGET regiontrack_render)
  set(REGIONTRACK_CONFIG_HAVE_RENDER 1)
endif()
# (MPI: only the module regiontrack_mpi.so links it, never the installed static libraries)
configure_package_config_file(cmake/regiontrackConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/regiontrackConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/regiontrack
                              PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/regiontrackConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/regiontrackConfig.cmake
              ${PROJECT_BINARY_DIR}/regiontrackConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/regiontrack)
