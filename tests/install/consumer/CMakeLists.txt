# A separate project using the installed regiontrack package (tests/install).
cmake_minimum_required(VERSION 3.25)
project(regiontrack_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(regiontrack 0.1 REQUIRED)

# nothing of regiontrack's build leaks: no warnings as errors, no build-tree paths
foreach(target regiontrack::options regiontrack::core regiontrack::sim)
  foreach(property INTERFACE_COMPILE_OPTIONS INTERFACE_INCLUDE_DIRECTORIES
                   INTERFACE_COMPILE_DEFINITIONS INTERFACE_LINK_OPTIONS)
    get_target_property(value ${target} ${property})
    if(value MATCHES "-Werror|-Wall|-fsanitize|REGIONTRACK_SOURCE_DIR")
      message(FATAL_ERROR "${target} ${property} leaks the build: ${value}")
    endif()
    foreach(tree "${REGIONTRACK_SOURCE_DIR}" "${REGIONTRACK_BUILD_DIR}")
      if(tree)
        string(FIND "${value}" "${tree}" at)
        if(NOT at EQUAL -1)
          message(FATAL_ERROR "${target} ${property} names ${tree}: ${value}")
        endif()
      endif()
    endforeach()
  endforeach()
endforeach()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE regiontrack::core regiontrack::scenes regiontrack::sim)
target_compile_definitions(consumer PRIVATE SCENES_DIR="${regiontrack_SCENES_DIR}")
