# The libFuzzer targets (preset `fuzz`, clang with ASan and UBSan; tools/fuzz.sh builds and runs
# them on their committed seed corpora, tests/fuzz/corpus/<target>/).
foreach(target scene study obj)
  add_executable(${target}_fuzzer ${target}_fuzzer.cpp)
  target_link_libraries(${target}_fuzzer PRIVATE regiontrack_scenes regiontrack_options)
  target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
  # the study seeds name the shipped scenes by a path relative to scenes/
  target_compile_definitions(${target}_fuzzer PRIVATE REGIONTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
