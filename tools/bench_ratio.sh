#!/bin/sh
# The closed loop against the physics alone, interleaved in one run (a shared machine's load
# then hits both alike): N rounds of
#   regiontrack run --duration 20 --no-robots-csv --quiet        (paper2d, the whole process)
#   bullet_only_benchmark scenes/paper2d.yaml 20                 (the same 49 Bullet bodies)
#   bullet_only_benchmark scenes/paper2d.yaml 20 --stock         (... in Bullet's own loops)
# and the medians of the wall times (whole processes), the ratios, and the median of each
# round's own ratio. The closed loop steps its bodies with BulletWorld's shortcuts (the same
# states bit for bit as Bullet's own loops, in about half the time), so its ratio to the
# physics alone is given against both: Bullet's own step of the same bodies (a minimal
# program stepping them; the headline ratio), and the physics as the closed loop runs it. With REF=BINARY another program joins each round (another build's regiontrack, e.g.
# main's: before/after on the same load).
#   [REF=path/to/regiontrack] tools/bench_ratio.sh [BUILD_DIR] [ROUNDS]
set -eu
build=${1:-build}
rounds=${2:-5}
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
wall() {  # wall seconds of a command, from the shell's clock
  start=$(date +%s.%N)
  "$@" > /dev/null
  end=$(date +%s.%N)
  echo "$end - $start" | bc -l
}
: > "$out/run"
: > "$out/bullet"
: > "$out/stock"
: > "$out/ref"
ref=${REF:-}
i=0
while [ "$i" -lt "$rounds" ]; do
  wall "$build/app/regiontrack" run "$root/scenes/paper2d.yaml" --duration 20 --no-robots-csv \
    --quiet --out "$out/r" >> "$out/run"
  wall "$build/tests/app/bullet_only_benchmark" "$root/scenes/paper2d.yaml" 20 >> "$out/bullet"
  wall "$build/tests/app/bullet_only_benchmark" "$root/scenes/paper2d.yaml" 20 --stock \
    >> "$out/stock"
  if [ -n "$ref" ]; then
    wall "$ref" run "$root/scenes/paper2d.yaml" --duration 20 --no-robots-csv --quiet \
      --out "$out/q" >> "$out/ref"
  fi
  i=$((i + 1))
done
median() { sort -g "$1" | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
run=$(median "$out/run")
bullet=$(median "$out/bullet")
printf 'regiontrack run (paper2d, 20 s, --no-robots-csv --quiet): median %.3f s of %s: %s\n' \
  "$run" "$rounds" "$(tr '\n' ' ' < "$out/run")"
printf 'bullet_only_benchmark (49 bodies, 20000 steps):             median %.3f s of %s: %s\n' \
  "$bullet" "$rounds" "$(tr '\n' ' ' < "$out/bullet")"
stock=$(median "$out/stock")
printf 'bullet_only_benchmark --stock (Bullet'"'"'s own loops):          median %.3f s of %s: %s\n' \
  "$stock" "$rounds" "$(tr '\n' ' ' < "$out/stock")"
# the headline ratio is to Bullet's own step (a minimal program stepping the same bodies); the
# second to the physics as the run steps it (the shortcuts)
printf 'ratio: %.2f (to the physics with the shortcuts: %.2f)\n' "$(echo "$run / $stock" | bc -l)" \
  "$(echo "$run / $bullet" | bc -l)"
# each round's own ratio (its runs seconds apart): on a VM whose speed drifts within the run,
# their median follows the drift less than the ratio of the two medians
paste "$out/run" "$out/stock" | awk '{printf "%.6f\n", $1 / $2}' > "$out/ratios"
paste "$out/run" "$out/bullet" | awk '{printf "%.6f\n", $1 / $2}' > "$out/fastratios"
printf 'median of the rounds'"'"' ratios: %.2f (%s); to the physics with the shortcuts: %.2f\n' \
  "$(median "$out/ratios")" "$(sort -g "$out/ratios" | awk '{printf "%.2f ", $1}')" \
  "$(median "$out/fastratios")"
if [ -n "$ref" ]; then
  refrun=$(median "$out/ref")
  printf 'REF %s: median %.3f s of %s: %s\n' "$ref" "$refrun" "$rounds" "$(tr '\n' ' ' < "$out/ref")"
  printf 'REF ratio: %.2f (to the physics with the shortcuts: %.2f)\n' \
    "$(echo "$refrun / $stock" | bc -l)" "$(echo "$refrun / $bullet" | bc -l)"
  paste "$out/ref" "$out/stock" | awk '{printf "%.6f\n", $1 / $2}' > "$out/refratios"
  paste "$out/ref" "$out/bullet" | awk '{printf "%.6f\n", $1 / $2}' > "$out/reffastratios"
  printf 'REF median of the rounds'"'"' ratios: %.2f; to the physics with the shortcuts: %.2f\n' \
    "$(median "$out/refratios")" "$(median "$out/reffastratios")"
fi
