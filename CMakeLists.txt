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
  option(REGIONTRACK_BUILD_TESTS "Build the GoogleTest suite" ON)
  option(REGIONTRACK_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
  option(REGIONTRACK_BUILD_RENDER "Build the OSMesa renderer" ON)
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
target_include_directories(regiontrack_options INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(regiontrack_options INTERFACE REGIONTRACK_VERSION="${PROJECT_VERSION}"
                                                         REGIONTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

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
