#!/usr/bin/env bash
# Coverage-guided fuzzing of the scene loader, the study loader and the OBJ mesh parser
# (libFuzzer, Debian's clang) with AddressSanitizer and UndefinedBehaviorSanitizer. Installs clang
# and its runtime when missing, builds the targets with CMake's preset `fuzz` (build-fuzz/: the
# flags are the project's own, REGIONTRACK_BUILD_FUZZERS), then runs each for a bounded time on a
# copy of its committed seed corpus (tests/fuzz/corpus/{scene,study,obj}/).
#
#   tools/fuzz.sh            # 30 s per target
#   tools/fuzz.sh 300        # 300 s per target
#   FUZZ_JOBS=2 tools/fuzz.sh
#
# Exit status: 0 no finding; 1 a crash, sanitizer report, leak, timeout or an exception other
# than the loader's own error (libFuzzer writes the input to build-fuzz/crash-* / timeout-* /
# leak-*).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
jobs="${FUZZ_JOBS:-1}"

tools/setup.sh --packages-only  # what the project's configure step finds
packages=(clang libclang-rt-14-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "fuzz: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

launcher=()
command -v ccache >/dev/null 2>&1 &&
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake --preset fuzz "${launcher[@]}" >/dev/null
targets=(scene study obj)
cmake --build --preset fuzz -j "$(nproc 2>/dev/null || echo 2)" --target "${targets[@]/%/_fuzzer}"

out=build-fuzz
status=0
for target in "${targets[@]}"; do
  corpus="$out/corpus-$target"
  mkdir -p "$corpus"
  cp -n tests/fuzz/corpus/"$target"/* "$corpus"/ 2>/dev/null || true
  echo "fuzz: $target for ${seconds} s"
  # -timeout: one input may take at most 5 s; -rss_limit_mb: 2 GB per input
  parallel=()
  [ "$jobs" -gt 1 ] && parallel=(-fork="$jobs")
  if ! (cd "$out" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
        "tests/fuzz/${target}_fuzzer" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
        -max_len=8192 "${parallel[@]}" -print_final_stats=1 "corpus-$target" > "fuzz-$target.log" 2>&1); then
    echo "fuzz: $target FOUND A PROBLEM, see $out/fuzz-$target.log"
    tail -40 "$out/fuzz-$target.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "$out/fuzz-$target.log" | tail -2
  fi
done
exit $status
