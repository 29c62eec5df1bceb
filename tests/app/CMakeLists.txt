# Scene-level tests: real scenes through the whole closed loop, and the command line.
regiontrack_add_test(shipped_scenes_test SOURCES shipped_scenes_test.cpp LIBS regiontrack_sim)
regiontrack_add_test(simulation_test SOURCES simulation_test.cpp LIBS regiontrack_sim)
regiontrack_add_test(obstacle_scenes_test SOURCES obstacle_scenes_test.cpp LIBS regiontrack_sim)
regiontrack_add_test(obstacle_monitor_scenes_test SOURCES obstacle_monitor_scenes_test.cpp
                     LIBS regiontrack_sim)
regiontrack_add_test(cli_test SOURCES cli_test.cpp LIBS regiontrack_output)
target_compile_definitions(cli_test PRIVATE REGIONTRACK_BINARY="$<TARGET_FILE:regiontrack>")
add_dependencies(cli_test regiontrack)

if(REGIONTRACK_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(step_benchmark step_benchmark.cpp)
    target_link_libraries(step_benchmark PRIVATE regiontrack_sim benchmark::benchmark regiontrack_options)
  endif()
endif()
