#!/usr/bin/python3
"""Paper against smooth (C2) potentials on the shipped scenes, both controllers: prints the
README's smoothness table (markdown). Run directories go to runs/smoothness/<scene>-<controller>-<potentials>.

    tools/smoothness_table.py [--bin build/app/cli/regiontrack] [--set key=value ...] [scenes ...]

Variants: the paper's potentials; controller.collision_potential=smooth; and that with
controller.region_smoothing=cubic_blend (width 0.1, docs/smooth_potentials.md). For a scene with
obstacles also that with controller.obstacle.potential=smooth (the C2 obstacle barrier on the
smooth distance, docs/obstacles.md section 2a): the rows before and after it are the obstacle
barrier's before and after. A one-step input jump is max_i |tau_i(k) - tau_i(k-1)| over a step;
the table counts the steps where it exceeds 5 N (summary.json: tau_jump_steps, peak_tau_jump).

    tools/smoothness_table.py corridor2d forest2d gate3d paper2d_obstacles   # the obstacle scenes
"""
import argparse
import json
import os
import subprocess
import sys

VARIANTS = {
    "paper": [],
    "smooth collision": ["controller.collision_potential=smooth"],
    "smooth collision + cubic blend": ["controller.collision_potential=smooth",
                                       "controller.region_smoothing=cubic_blend"],
}
# only for scenes with obstacles
OBSTACLE_VARIANTS = {
    "smooth collision + cubic blend + smooth obstacles": [
        "controller.collision_potential=smooth", "controller.region_smoothing=cubic_blend",
        "controller.obstacle.potential=smooth"],
}


def has_obstacles(path):
    with open(path) as f:
        return any(line.startswith("obstacles:") for line in f)


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenes", nargs="*", default=["paper2d", "paper3d", "ring2d"])
    default_bin = next((os.path.join(root, b) for b in ("build/app/cli/regiontrack",
                                                        "build/app/regiontrack")
                        if os.path.exists(os.path.join(root, b))), "build/app/cli/regiontrack")
    parser.add_argument("--bin", default=default_bin)
    parser.add_argument("--set", action="append", default=[], help="extra scene override")
    parser.add_argument("--out", default=os.path.join(root, "runs/smoothness"))
    args = parser.parse_args()

    rows = []
    for scene in args.scenes:
        variants = dict(VARIANTS)
        if has_obstacles(os.path.join(root, "scenes", scene + ".yaml")):
            variants.update(OBSTACLE_VARIANTS)
        for controller in ("proposed", "conventional"):
            for variant, keys in variants.items():
                out = os.path.join(args.out,
                                   f"{scene}-{controller}-{variant.replace(' + ', '-').replace(' ', '_')}")
                cmd = [args.bin, "run", os.path.join(root, "scenes", scene + ".yaml"),
                       "--controller", controller, "--quiet", "--no-robots-csv", "--out", out]
                for key in keys + args.set:
                    cmd += ["--set", key]
                status = subprocess.run(cmd).returncode
                if status not in (0, 3):
                    sys.exit(f"{' '.join(cmd)} exited with {status}")
                with open(os.path.join(out, "summary.json")) as f:
                    rows.append((scene, controller, variant, json.load(f)))

    print("| scene | controller | potentials | peak \\|tau\\| (N) at t (s) | steps with a jump > 5 N "
          "| largest one-step jump (N) | all inside from (s) | min sep T (r) | success |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scene, controller, variant, s in rows:
        inside = "never" if s["time_all_inside"] is None else f"{s['time_all_inside']:.2f}"
        cells = [scene, controller, variant,
                 f"{s['peak_tau_norm']:.1f} at {s['peak_tau_time']:.3f}",
                 str(s["tau_jump_steps"]), f"{s['peak_tau_jump']:.2f}", inside,
                 f"{s['min_sep_T']:.3f} ({s['safe_distance_r']})",
                 "yes" if s["success"] else "no: " + (s["failure_reason"] or "")]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
