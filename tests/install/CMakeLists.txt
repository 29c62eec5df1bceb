# The installed package from a separate project: install this build into a temporary prefix,
# configure, build and run tests/install/consumer against it (install_consumer.cmake).
add_test(NAME install.consumer_builds_and_runs
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
                 -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
                 -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install.consumer_builds_and_runs PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
