#!/usr/bin/env bash
# Run a scene with both controllers (same gains, same seed) and draw the comparison.
#   tools/compare.sh SCENE.yaml [extra regiontrack run options...]
# Writes runs/<scene>-proposed, runs/<scene>-conventional and runs/<scene>-compare/ (figures).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ]; then
  echo "usage: tools/compare.sh SCENE.yaml [regiontrack run options...]" >&2
  exit 2
fi
scene=$1
shift
name=$(basename "$scene" .yaml)
bin=build/app/regiontrack
[ -x "$bin" ] || tools/setup.sh --no-run
status=0
for controller in proposed conventional; do
  "$bin" run "$scene" --controller "$controller" --out "runs/$name-$controller" --quiet "$@" || status=$?
  # a run that stopped (status 3) still wrote its outputs; anything else is an error
  if [ "$status" -ne 0 ] && [ "$status" -ne 3 ]; then exit "$status"; fi
done
tools/plot_run.py "runs/$name-proposed" "runs/$name-conventional" --out "runs/$name-compare"
