#!/usr/bin/env bash
# Coverage-guided fuzzing of the scene and study loaders (libFuzzer, Debian's clang) with
# AddressSanitizer and UndefinedBehaviorSanitizer. Installs clang and its runtime when missing,
# builds build-fuzz/scene_fuzzer and build-fuzz/study_fuzzer, then runs each for a bounded time
# on a copy of its committed seed corpus (tests/fuzz/corpus/{scene,study}/).
#
#   tools/fuzz.sh            # 30 s per target
#   tools/fuzz.sh 300        # 300 s per target
#   FUZZ_JOBS=2 tools/fuzz.sh
#
# Exit status: 0 no finding; 1 a crash, sanitizer report, leak, timeout or an exception other
# than SceneError (libFuzzer writes the input to build-fuzz/crash-* / timeout-* / leak-*).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
jobs="${FUZZ_JOBS:-1}"

packages=(clang libclang-rt-14-dev libyaml-cpp-dev libeigen3-dev)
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

out=build-fuzz
mkdir -p "$out/obj"
flags=(-std=c++20 -O1 -g -fno-omit-frame-pointer -ffp-contract=off -fsanitize=fuzzer-no-link,address,undefined
       -fno-sanitize-recover=undefined -I. -I/usr/include/eigen3
       "-DREGIONTRACK_SOURCE_DIR=\"$PWD\"" "-DREGIONTRACK_VERSION=\"fuzz\"")
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(ccache)

# the loaders and what they call: every source of scenes/ and core/ (Eigen and yaml-cpp only)
objects=()
for src in scenes/*.cpp core/*.cpp; do
  obj="$out/obj/$(echo "$src" | tr / _).o"
  if [ ! -f "$obj" ] || [ "$src" -nt "$obj" ] || [ -n "$(find scenes core -name '*.h' -newer "$obj" -print -quit)" ]; then
    echo "fuzz: compiling $src"
    "${launcher[@]}" clang++ "${flags[@]}" -c "$src" -o "$obj"
  fi
  objects+=("$obj")
done

status=0
for target in scene study; do
  exe="$out/${target}_fuzzer"
  clang++ "${flags[@]}" -fsanitize=fuzzer "tests/fuzz/${target}_fuzzer.cpp" "${objects[@]}" -lyaml-cpp -o "$exe"
  corpus="$out/corpus-$target"
  mkdir -p "$corpus"
  cp -n tests/fuzz/corpus/"$target"/* "$corpus"/ 2>/dev/null || true
  echo "fuzz: $target for ${seconds} s"
  # -timeout: one input may take at most 5 s; -rss_limit_mb: 2 GB per input
  parallel=()
  [ "$jobs" -gt 1 ] && parallel=(-fork="$jobs")
  if ! (cd "$out" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
        "./${target}_fuzzer" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -max_len=8192 \
        "${parallel[@]}" -print_final_stats=1 "corpus-$target" > "fuzz-$target.log" 2>&1); then
    echo "fuzz: $target FOUND A PROBLEM, see $out/fuzz-$target.log"
    tail -40 "$out/fuzz-$target.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "$out/fuzz-$target.log" | tail -2
  fi
done
exit $status
