# Scene-level tests: real scenes through the whole closed loop, and the command line.
regiontrack_add_test(shipped_scenes_test SOURCES shipped_scenes_test.cpp LIBS regiontrack_sim)
regiontrack_add_test(simulation_test SOURCES simulation_test.cpp LIBS regiontrack_sim)
regiontrack_add_test(run_tally_test SOURCES run_tally_test.cpp LIBS regiontrack_output)
regiontrack_add_test(obstacle_scenes_test SOURCES obstacle_scenes_test.cpp LIBS regiontrack_output)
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
regiontrack_add_test(saturation_test SOURCES saturation_test.cpp LIBS regiontrack_output)
regiontrack_add_test(step_allocation_test SOURCES step_allocation_test.cpp LIBS regiontrack_sim)
# its replacement operator new/delete are malloc/free; with -fsanitize at -O2 GCC 12 inlines
# gtest's `new TestClass` into our operator delete and warns falsely of a mismatched pair
target_compile_options(step_allocation_test PRIVATE -Wno-mismatched-new-delete)
regiontrack_add_test(thread_pool_test SOURCES thread_pool_test.cpp LIBS regiontrack_common)
regiontrack_add_test(overlap_governor_test SOURCES overlap_governor_test.cpp LIBS regiontrack_sim)
regiontrack_add_test(task_queue_test SOURCES task_queue_test.cpp LIBS regiontrack_common)
regiontrack_add_test(progress_line_test SOURCES progress_line_test.cpp LIBS regiontrack_output)
regiontrack_add_test(lifetime_test SOURCES lifetime_test.cpp LIBS regiontrack_output)

# Golden outputs: every shipped scene's outputs, both controllers, against the committed SHA-256
# table (tests/app/golden_outputs.txt; tools/golden_outputs.py --write regenerates it).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
# Under a sanitizer (ten times slower) each case runs once, with the fast path; the Release
# suite also runs it as plain Bullet.
set(golden_options "")
if(REGIONTRACK_SANITIZE OR REGIONTRACK_SANITIZE_THREAD)
  set(golden_options --fast-path-only)
endif()
add_test(NAME GoldenOutputs.ShippedScenes
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/golden_outputs.py --check
                 --binary $<TARGET_FILE:regiontrack> ${golden_options})

# The physics alone (tools/bench_ratio.sh): not a ctest, a yardstick for `regiontrack run`.
add_executable(bullet_only_benchmark bullet_only_benchmark.cpp)
target_link_libraries(bullet_only_benchmark PRIVATE regiontrack_physics regiontrack_scenes
                                                    regiontrack_options)
# ... which refuses a bad scene with its message and status 2 instead of aborting
add_test(NAME BulletOnlyBenchmark.BadSceneIsRefusedWithStatus2
         COMMAND sh -c "out=$(\"$1\" /nonexistent/scene.yaml 1 2>&1); rc=$?; echo \"$out\"; \
test $rc -eq 2 && echo \"$out\" | grep -q 'cannot open the scene file'"
                 sh $<TARGET_FILE:bullet_only_benchmark>)

# The one output writer, and the reliability of `run` end to end.
regiontrack_add_test(output_writer_test SOURCES output_writer_test.cpp LIBS regiontrack_common)
regiontrack_add_test(signal_cleanup_test SOURCES signal_cleanup_test.cpp LIBS regiontrack_common)
regiontrack_add_test(reliability_test SOURCES reliability_test.cpp LIBS regiontrack_common)
target_compile_definitions(reliability_test PRIVATE REGIONTRACK_BINARY="$<TARGET_FILE:regiontrack>")
add_dependencies(reliability_test regiontrack)
if(TARGET regiontrack_render)
  target_compile_definitions(reliability_test PRIVATE REGIONTRACK_HAVE_RENDER)
endif()

# the modules loaded on use (app/common/module_loader.h)
regiontrack_add_test(module_loader_test SOURCES module_loader_test.cpp LIBS regiontrack_common)
if(TARGET regiontrack_osmesa)
  add_dependencies(module_loader_test regiontrack_osmesa)
  target_compile_definitions(module_loader_test PRIVATE
                             REGIONTRACK_MODULE_BUILD_DIR="$<TARGET_FILE_DIR:regiontrack_osmesa>")
endif()

# The one frame builder of run --frames and rt.render_frame, obstacles included (needs render/).
if(TARGET regiontrack_render)
  regiontrack_add_test(frame_recorder_test SOURCES frame_recorder_test.cpp
                       LIBS regiontrack_output regiontrack_render)
endif()

# The CSV number text and the run's CSV files against fmt's `{}`, the formatter they replaced.
find_package(fmt CONFIG REQUIRED)  # the reference formatter
regiontrack_add_test(csv_text_test SOURCES csv_text_test.cpp LIBS regiontrack_output fmt::fmt)
regiontrack_add_test(run_outputs_test SOURCES run_outputs_test.cpp LIBS regiontrack_output fmt::fmt)
