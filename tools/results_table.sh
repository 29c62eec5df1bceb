#!/usr/bin/env bash
# Runs every shipped scene with both controllers (same gains and seed) and prints the README's
# results table (markdown). Run directories go to runs/results/<scene>-<controller>.
#   tools/results_table.sh [scene names...]     (default: paper2d paper3d ring2d tight2d)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/app/regiontrack
[ -x "$bin" ] || tools/setup.sh --no-run
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(paper2d paper3d ring2d tight2d)
for scene in "${scenes[@]}"; do
  for controller in proposed conventional; do
    "$bin" run "scenes/$scene.yaml" --controller "$controller" --quiet --no-robots-csv \
      --out "runs/results/$scene-$controller" || [ $? -eq 3 ]
  done
done
/usr/bin/python3 - "${scenes[@]}" <<'PY'
import json
import sys

print("| scene | controller | success | all inside from (s) | strictly inside at end "
      "| final max violation (m) | min sep T (r) | min clearance (m) | collision steps "
      "| peak \\|tau\\| (N) | peak ratio | final max \\|s\\| (m/s) | final max \\|dzeta\\| |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for scene in sys.argv[1:]:
    runs = {c: json.load(open(f"runs/results/{scene}-{c}/summary.json"))
            for c in ("proposed", "conventional")}
    ratio = runs["proposed"]["peak_tau_norm"] / runs["conventional"]["peak_tau_norm"]
    for c, s in runs.items():
        success = "yes" if s["success"] else "no: " + (s["failure_reason"] or "")
        inside = "never" if s["time_all_inside"] is None else f"{s['time_all_inside']:.2f}"
        cells = [scene, c, success, inside, f"{s['final_n_inside_strict']}/{s['n_robots']}",
                 f"{s['final_max_violation']:.3f}", f"{s['min_sep_T']:.3f} ({s['safe_distance_r']})",
                 ("" if s["min_clearance_exact"] else ">= ") + f"{s['min_clearance_world']:.3f}",
                 str(s["collision_steps"]),
                 f"{s['peak_tau_norm']:.1f}", f"{ratio:.2f}" if c == "proposed" else "",
                 f"{s['final_max_s']:.3f}", f"{s['final_max_dzeta']:.3f}"]
        print("| " + " | ".join(cells) + " |")
PY
