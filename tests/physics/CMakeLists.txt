# tests/physics/: tests of physics/ (one per source file) and its benchmark.
foreach(t bullet_world separation_monitor obstacle_monitor obstacle_bodies)
  regiontrack_add_test(${t}_test SOURCES ${t}_test.cpp LIBS regiontrack_physics)
endforeach()

# Google Benchmark program, not registered with ctest: build-*/tests/physics/physics_benchmark
if(REGIONTRACK_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG QUIET)
  if(benchmark_FOUND)
    add_executable(physics_benchmark physics_benchmark.cpp)
    target_link_libraries(physics_benchmark PRIVATE regiontrack_physics benchmark::benchmark
                                                    regiontrack_options)
  endif()
endif()

# FCL's broadphase managers on the separation monitor's query, to choose one per N:
# build-*/tests/physics/broadphase_benchmark (not registered with ctest)
if(REGIONTRACK_BUILD_BENCHMARKS AND benchmark_FOUND)
  add_executable(broadphase_benchmark broadphase_benchmark.cpp)
  target_link_libraries(broadphase_benchmark PRIVATE regiontrack_physics fcl Eigen3::Eigen
                                                      benchmark::benchmark regiontrack_options)
endif()
