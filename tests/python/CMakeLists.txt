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
# Under ASan (REGIONTRACK_SANITIZE) the interpreter is not instrumented, so the ASan runtime must
# be loaded first (LD_PRELOAD) for the instrumented module to load at all; and CPython does not
# free its own objects at exit by design, so the leak check is off in these processes (the
# libraries the module calls are leak-checked by the C++ tests; address and UB checks stay on).
if(REGIONTRACK_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  # libstdc++ too: the interpreter is C, so without it ASan's __cxa_throw interceptor finds no
  # real function at start-up and the first C++ exception in the module aborts (CHECK failed)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                  OUTPUT_VARIABLE cxx_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(sanitizer_env
      "LD_PRELOAD=set:${asan_runtime}:${cxx_runtime};ASAN_OPTIONS=string_append::detect_leaks=0")
endif()
foreach(test_file ${python_tests})
  get_filename_component(name ${test_file} NAME_WE)
  add_test(NAME python.${name}
           COMMAND ${REGIONTRACK_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${REGIONTRACK_PYTHON_DIR};REGIONTRACK_BINARY=$<TARGET_FILE:regiontrack>"
    TIMEOUT 900)
  if(sanitizer_env)
    set_property(TEST python.${name} PROPERTY ENVIRONMENT_MODIFICATION ${sanitizer_env})
  endif()
endforeach()
