# The Python module's pytest suite, one ctest test per file, against the module in this build
# tree (PYTHONPATH) with the interpreter it was built for.
if(NOT REGIONTRACK_HAVE_PYTHON)
  return()
endif()
execute_process(COMMAND ${REGIONTRACK_PYTHON_EXECUTABLE} -c "import pytest"
                RESULT_VARIABLE no_pytest OUTPUT_QUIET ERROR_QUIET)
if(no_pytest)
  message(STATUS "tests/python: pytest not found (python3-pytest), the Python tests are skipped")
  return()
endif()
file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(test_file ${python_tests})
  get_filename_component(name ${test_file} NAME_WE)
  add_test(NAME python.${name}
           COMMAND ${REGIONTRACK_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${REGIONTRACK_PYTHON_DIR};REGIONTRACK_BINARY=$<TARGET_FILE:regiontrack>"
    TIMEOUT 900)
endforeach()
