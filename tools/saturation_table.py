#!/usr/bin/python3
"""paper2d (or another scene) with actuator limits: plain clipping against freeze_adaptation,
both controllers. Prints the README's saturation table (markdown). Run directories go to
runs/saturation/<scene>-<controller>-<max_force>-<mode>.

    tools/saturation_table.py [--scene paper2d] [--limits 20 10] [--no-run] [--bin PATH]

Per run: peak commanded and applied |tau|, saturated fraction of robot-steps, the longest
saturation episode, the largest beta_hat and the largest |theta_hat - theta| of any robot over
the run (from robots.csv, recorded every output.record_every steps; theta = [true mass, true
damping] from scene.resolved.yaml), the time all inside, min T-space separation and the verdict.
"""
import argparse
import csv
import json
import os
import subprocess
import sys


def resolved_truth(path):
    """[(mass, damping)] per robot from scene.resolved.yaml (flow or block lists)."""
    text = open(path).read().splitlines()
    values = {}
    for key in ("mass", "damping"):
        for k, line in enumerate(text):
            if line.strip().startswith(key + ":"):
                rest = line.split(":", 1)[1].strip()
                if rest.startswith("["):
                    values[key] = [float(v) for v in rest.strip("[]").split(",")]
                else:
                    items = []
                    for follow in text[k + 1:]:
                        if not follow.strip().startswith("- "):
                            break
                        items.append(float(follow.strip()[2:]))
                    values[key] = items
                break
    return list(zip(values["mass"], values["damping"]))


def estimates(run_dir):
    truth = resolved_truth(os.path.join(run_dir, "scene.resolved.yaml"))
    max_beta, max_theta_error = 0.0, 0.0
    with open(os.path.join(run_dir, "robots.csv"), newline="") as f:
        for r in csv.DictReader(f):
            i = int(r["id"])
            max_beta = max(max_beta, float(r["beta_hat"]))
            dm = float(r["theta_hat_M"]) - truth[i][0]
            de = float(r["theta_hat_eta"]) - truth[i][1]
            max_theta_error = max(max_theta_error, (dm * dm + de * de) ** 0.5)
    return max_beta, max_theta_error


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    default_bin = next((os.path.join(root, b) for b in ("build/app/cli/regiontrack",
                                                        "build/app/regiontrack")
                        if os.path.exists(os.path.join(root, b))), "build/app/cli/regiontrack")
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default="paper2d")
    parser.add_argument("--limits", nargs="+", default=["20", "10"])
    parser.add_argument("--bin", default=default_bin)
    parser.add_argument("--no-run", action="store_true", help="only summarise existing runs")
    parser.add_argument("--out", default=os.path.join(root, "runs/saturation"))
    args = parser.parse_args()

    runs = [("unlimited", "none")] + [(f, m) for f in args.limits
                                      for m in ("none", "freeze_adaptation")]
    print("| controller | max_force (N) | saturation | peak commanded (N) | peak applied (N) "
          "| saturated robot-steps | longest episode (s) | max beta_hat | max \\|theta_hat - theta\\| "
          "| all inside from (s) | min sep T | success |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for controller in ("proposed", "conventional"):
        for limit, mode in runs:
            out = os.path.join(args.out, f"{args.scene}-{controller}-{limit}-{mode}")
            if not args.no_run:
                cmd = [args.bin, "run", os.path.join(root, "scenes", args.scene + ".yaml"),
                       "--controller", controller, "--quiet", "--out", out,
                       "--set", "controller.saturation=" + mode]
                if limit != "unlimited":
                    cmd += ["--set", "robots.max_force=" + limit]
                status = subprocess.run(cmd).returncode
                if status not in (0, 3):
                    sys.exit(f"{' '.join(cmd)} exited with {status}")
            with open(os.path.join(out, "summary.json")) as f:
                s = json.load(f)
            beta, theta = estimates(out)
            inside = "never" if s["time_all_inside"] is None else f"{s['time_all_inside']:.2f}"
            cells = [controller, limit, mode if limit != "unlimited" else "",
                     f"{s['peak_tau_norm']:.1f}", f"{s['peak_tau_applied']:.1f}",
                     f"{100 * s['saturated_fraction']:.2f}%", f"{s['longest_saturation_s']:.3f}",
                     f"{beta:.3f}", f"{theta:.3f}", inside, f"{s['min_sep_T']:.3f}",
                     "yes" if s["success"] else "no: " + (s["failure_reason"] or "")]
            print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
