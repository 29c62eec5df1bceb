find_package(GTest REQUIRED)
include(GoogleTest)

# The tests find the shipped scenes in the source tree; only test programs carry its path, so the
# libraries' objects do not depend on where the tree is checked out.
add_compile_definitions(REGIONTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# regiontrack_add_test(NAME SOURCES... LIBS ...): one GoogleTest executable registered with ctest.
function(regiontrack_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main regiontrack_options)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(dir core physics scenes render app study)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# the Python module's pytest suite and the installed package's consumer test
foreach(dir python install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
