#!/usr/bin/env bash
# The one test command (CI runs it: .ci/run). Stages, each timed (the times are printed at the
# end, also when a stage fails; docs/development.md has the budget and the cold times measured):
#   release  set up (install, configure, build Release), run the whole ctest suite, and build the
#            documentation site (tools/docs.sh: strict, links and anchors checked)
#   asan     build with ASan + UBSan (preset `asan`: -O1 -g1, build-asan-ci/) and run the whole
#            ctest suite under it, leak checking on (off only in the mpirun'ed ranks: Open MPI's
#            own allocations at exit, tests/study/batch_cli_test.cpp); any report fails it
#   tsan     build with TSan (preset `tsan`: -O1 -g1, build-tsan/, no render, only the programs it
#            runs) and run the threaded and batch tests under it
#   fuzz     tools/fuzz.sh (libFuzzer targets of the scene and study loaders and the OBJ parser,
#            preset `fuzz`, bounded time)
# Default: all four, in that order. Choose with REGIONTRACK_TEST_STAGES, e.g.
#   REGIONTRACK_TEST_STAGES="release fuzz" tools/test.sh
# Extra arguments go to the release stage's ctest (e.g. tools/test.sh -R Cli).
#
# Sanitizer reports: every process the tests start (the test programs, the regiontrack binary
# they run, the Python interpreter that imports the module) writes its reports to
# BUILD/sanitizer-logs/ (log_path); a stage fails when ctest fails or when any report was
# written, even by a child process whose exit status a test did not look at. Suppressions are
# for third-party libraries' own issues only, each with its reason: tools/sanitizers/.
set -euo pipefail
cd "$(dirname "$0")/.."

stages=${REGIONTRACK_TEST_STAGES:-release asan tsan fuzz}
jobs=$(nproc 2>/dev/null || echo 2)
launcher=()
command -v ccache >/dev/null 2>&1 &&
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
report=()

current=""  # the stage running now: the EXIT trap names it when it fails
stage_start=0
times_file=""
trap 'status=$?; rm -f "${times_file:-}"; [ -n "$current" ] && echo "test.sh: stage $current FAILED (status $status)" \
  "after $(($(date +%s) - stage_start)) s; passed before it: ${report[*]:-none}" >&2' EXIT
# a signal (a CI timeout, ^C) exits with 128 + its number, so the EXIT trap reports that status
# rather than the last finished command's
trap 'exit 129' HUP
trap 'exit 130' INT
trap 'exit 143' TERM

# children_cpu VAR: CPU seconds (user + system) of every finished child process so far into VAR
# (bash's `times`, second line; run in this shell, not in a subshell, whose `times` are its own):
# on a shared machine a stage's CPU time, not its wall time, says how long it takes on a machine
# of its own
times_file=$(mktemp)
children_cpu() {
  times >"$times_file"
  printf -v "$1" '%s' "$(awk 'NR == 2 { n = 0; for (i = 1; i <= 2; ++i) { split($i, t, /[ms]/)
                                  n += 60 * t[1] + t[2] }; printf "%d", n }' "$times_file")"
}

stage() {  # stage NAME COMMAND...: runs and times one stage; a failure stops the script
  current=$1
  shift
  stage_start=$(date +%s)
  local cpu_start cpu_end
  children_cpu cpu_start
  echo "test.sh: stage $current"
  "$@"
  children_cpu cpu_end
  local wall=$(($(date +%s) - stage_start)) cpu=$((cpu_end - cpu_start))
  report+=("$current ${wall} s (CPU ${cpu} s)")
  echo "test.sh: stage $current passed in ${wall} s wall, ${cpu} s CPU (user + system)"
  current=""
}

release() {
  tools/setup.sh --no-run
  ctest --test-dir build --no-tests=error --output-on-failure -j "$jobs" "$@"
  tools/docs.sh build  # the documentation site: strict, every link and anchor, the CLI page
}

# sanitizer_logs DIR: a fresh, empty report directory
sanitizer_logs() {
  rm -rf "$1"
  mkdir -p "$1"
}
# check_sanitizer_logs DIR: fails (printing them) when any process wrote a report
check_sanitizer_logs() {
  local logs
  logs=$(find "$1" -type f -size +0 | sort)
  [ -z "$logs" ] && return 0
  echo "test.sh: sanitizer reports in $1:" >&2
  for f in $logs; do
    echo "==== $f" >&2
    head -80 "$f" >&2
  done
  return 1
}

supp=$PWD/tools/sanitizers
asan() {
  cmake --preset asan "${launcher[@]}" >/dev/null
  cmake --build --preset asan -j "$jobs"
  local logs=$PWD/build-asan-ci/sanitizer-logs status=0
  sanitizer_logs "$logs"
  # leaks are reported (and fail the test) too; UBSan stops at the first report
  ASAN_OPTIONS=detect_leaks=1:log_path=$logs/asan \
    LSAN_OPTIONS=suppressions=$supp/lsan.supp:print_suppressions=0 \
    UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:log_path=$logs/ubsan \
    ctest --test-dir build-asan-ci --no-tests=error --output-on-failure -j "$jobs" || status=$?
  check_sanitizer_logs "$logs" || status=1
  return $status
}

# The tests that run threads: the thread pool and the study's task queue, the chunked
# (parallel) controller stages, the simulation's and the obstacle scenes' thread-count
# independence, the parallel step without allocation, and every batch test (threads; mpirun
# is excluded: Open MPI's own uninstrumented threads are not ours to check).
tsan_tests='ThreadPool\.|TaskQueue\.|Simulation\.|Controller\.Chunked|Neighbor|BitIdenticalAcrossThreadCounts|StepAllocation\.Parallel|BatchCliTest|BatchReliabilityTest'
tsan() {
  cmake --preset tsan "${launcher[@]}" >/dev/null
  cmake --build --preset tsan -j "$jobs" --target regiontrack simulation_test controller_test \
    neighbors_test thread_pool_test task_queue_test obstacle_scenes_test step_allocation_test \
    batch_cli_test batch_reliability_test
  local logs=$PWD/build-tsan/sanitizer-logs status=0
  sanitizer_logs "$logs"
  # TSan needs fewer random bits of mmap than recent kernels use: run without ASLR
  local runner=()
  command -v setarch >/dev/null 2>&1 && runner=(setarch "$(uname -m)" -R)
  TSAN_OPTIONS=halt_on_error=1:log_path=$logs/tsan:suppressions=$supp/tsan.supp \
    "${runner[@]}" ctest --test-dir build-tsan --no-tests=error --output-on-failure -j "$jobs" -R "$tsan_tests" \
    -E Mpirun || status=$?
  check_sanitizer_logs "$logs" || status=1
  return $status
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
