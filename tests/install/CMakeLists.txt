# The installed package from a separate project: install this build into a temporary prefix,
# configure, build and run tests/install/consumer against it (install_consumer.cmake).
# The work directory lies outside the source and build trees, so that a build path leaked into
# the installed files cannot resolve by accident.
string(MD5 tag "${CMAKE_BINARY_DIR}")
string(SUBSTRING "${tag}" 0 12 tag)
set(work_dir "/tmp/regiontrack-install-test-${tag}")
if(DEFINED ENV{TMPDIR})
  set(work_dir "$ENV{TMPDIR}/regiontrack-install-test-${tag}")
endif()
# A sanitized build installs instrumented libraries: its consumer must link the same runtime,
# and the interpreter that imports the installed module must preload it (as tests/python does).
set(sanitizer_link "")
set(sanitizer_preload "")
if(REGIONTRACK_SANITIZE)
  set(sanitizer_link "-fsanitize=address,undefined")
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE sanitizer_preload OUTPUT_STRIP_TRAILING_WHITESPACE)
elseif(REGIONTRACK_SANITIZE_THREAD)
  set(sanitizer_link "-fsanitize=thread")
endif()
add_test(NAME install.consumer_builds_and_runs
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
                 -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${work_dir} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 -DMODULE_DIR=${REGIONTRACK_MODULE_INSTALL_DIR}
                 -DHAVE_RENDER=$<TARGET_EXISTS:regiontrack_osmesa>
                 -DHAVE_MPI=$<TARGET_EXISTS:regiontrack_mpi>
                 -DSANITIZER_LINK_FLAGS=${sanitizer_link} -DSANITIZER_PRELOAD=${sanitizer_preload}
                 -DPYTHON_EXECUTABLE=$<$<BOOL:${REGIONTRACK_HAVE_PYTHON}>:${REGIONTRACK_PYTHON_EXECUTABLE}>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install.consumer_builds_and_runs PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
