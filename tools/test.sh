#!/usr/bin/env bash
# The one test command (CI runs it: .ci/run). Stages, each timed (the times are printed at the
# end; README "Reliability" has the CI budget):
#   release  set up (install, configure, build Release) and run the whole ctest suite
#   asan     build with ASan + UBSan (RelWithDebInfo, preset `asan`, build-asan-ci/) and run the
#            whole ctest suite under it (any report fails the stage)
#   tsan     build with TSan (preset `tsan`, build-tsan/, no render) and run the threaded and
#            batch tests under it
#   fuzz     tools/fuzz.sh (the scene and study loaders' libFuzzer targets, bounded time)
# Default: release and fuzz, the stages run to the end on this machine so far. The sanitizer
# stages are built and ready but have not yet passed once here (the 2-core machine was shared
# by the whole team's builds): run them with
#   REGIONTRACK_TEST_STAGES="release asan tsan fuzz" tools/test.sh
# and make them the default once they pass. Extra arguments go to the release stage's ctest
# (e.g. tools/test.sh -R Cli).
set -euo pipefail
cd "$(dirname "$0")/.."

stages=${REGIONTRACK_TEST_STAGES:-release fuzz}
jobs=$(nproc 2>/dev/null || echo 2)
launcher=()
command -v ccache >/dev/null 2>&1 &&
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
report=()

stage() {  # stage NAME COMMAND...: runs and times one stage; a failure stops the script
  local name=$1 start
  shift
  start=$(date +%s)
  echo "test.sh: stage $name"
  "$@"
  report+=("$name $(($(date +%s) - start)) s")
  echo "test.sh: stage $name passed in $(($(date +%s) - start)) s"
}

release() {
  tools/setup.sh --no-run
  ctest --test-dir build --output-on-failure -j "$jobs" "$@"
}

asan() {
  cmake --preset asan "${launcher[@]}" >/dev/null
  cmake --build --preset asan -j "$jobs"
  # leaks are reported (and fail the test) too; UBSan stops at the first report
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    ctest --preset asan -j "$jobs"
}

# The tests that run threads: the thread pool and chunked (parallel) stages, the simulation's
# thread-count independence, and every batch test (threads; mpirun is excluded: Open MPI's
# own uninstrumented threads are not ours to check).
tsan_tests='Simulation\.|Controller\.Chunked|Neighbor|BatchCliTest|BatchReliabilityTest'
tsan() {
  cmake --preset tsan "${launcher[@]}" >/dev/null
  cmake --build --preset tsan -j "$jobs" --target regiontrack simulation_test controller_test \
    neighbors_test batch_cli_test batch_reliability_test
  # TSan needs fewer random bits of mmap than recent kernels use: run without ASLR
  local runner=()
  command -v setarch >/dev/null 2>&1 && runner=(setarch "$(uname -m)" -R)
  TSAN_OPTIONS=halt_on_error=1 "${runner[@]}" ctest --preset tsan -j "$jobs" -R "$tsan_tests" \
    -E Mpirun
}

fuzz() {
  if [ -x tools/fuzz.sh ]; then
    tools/fuzz.sh
  else
    echo "test.sh: tools/fuzz.sh is missing" >&2
    return 1
  fi
}

for s in $stages; do
  case $s in
    release) stage release release "$@" ;;
    asan) stage asan asan ;;
    tsan) stage tsan tsan ;;
    fuzz) stage fuzz fuzz ;;
    *) echo "test.sh: unknown stage '$s' (release asan tsan fuzz)" >&2; exit 2 ;;
  esac
done
echo "test.sh: all stages passed: ${report[*]}"
