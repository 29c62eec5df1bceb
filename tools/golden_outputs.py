#!/usr/bin/env python3
"""Golden outputs: SHA-256 of every output of every shipped scene, compared with a committed table.

Runs each scene of scenes/*.yaml with both controllers (and paper2d with each actuator-limit and
smooth-potential option) through `regiontrack run`, once with Bullet's fast path and once as plain
Bullet (`--plain-bullet`, which must give the same bytes), then hashes robots.csv, timeseries.csv,
region.csv (2D), scene.resolved.yaml (without its `# source:` line, the checkout's path) and
summary.json. summary.json is hashed without the fields that differ from run to run by design
(wall_seconds, realtime_factor, stage_seconds, run_id): its other values are parsed and written
back in one canonical form (Python's float repr round-trips every double exactly, so any changed
bit changes the hash).

  tools/golden_outputs.py --check                 compare with tests/app/golden_outputs.txt (exit 1
                                                  on a difference, naming each changed output)
  tools/golden_outputs.py --write                 regenerate the table (review the diff: a changed
                                                  line is a changed result)
  --binary PATH                                   the regiontrack binary (default build/app/regiontrack)
  --work DIR                                      where the runs go (default: a temporary directory,
                                                  removed afterwards)
  --fast-path-only                                without the plain-Bullet second run of each case
"""
import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TABLE = os.path.join(REPO, "tests", "app", "golden_outputs.txt")
SHIPPED = sorted(os.path.splitext(f)[0] for f in os.listdir(os.path.join(REPO, "scenes"))
                 if f.endswith(".yaml"))
# (name, scene, controller, overrides): every shipped scene with both laws, and the options that
# change the law's path on the paper scene
CASES = [(f"{s}-{c}", s, c, []) for s in SHIPPED for c in ("proposed", "conventional")] + [
    ("paper2d-proposed-clip20", "paper2d", "proposed", ["robots.max_force=20"]),
    ("paper2d-proposed-freeze20", "paper2d", "proposed",
     ["robots.max_force=20", "controller.saturation=freeze_adaptation"]),
    ("paper2d-proposed-smooth", "paper2d", "proposed",
     ["controller.collision_potential=smooth", "controller.region_smoothing=cubic_blend"]),
]
OUTPUTS = ["robots.csv", "timeseries.csv", "region.csv", "scene.resolved.yaml", "summary.json"]
VOLATILE = ("wall_seconds", "realtime_factor", "stage_seconds", "run_id")


def digest(path):
    with open(path, "rb") as f:
        data = f.read()
    if os.path.basename(path) == "scene.resolved.yaml":
        # its header names the scene file it was resolved from: where the checkout is
        data = b"".join(line for line in data.splitlines(keepends=True)
                        if not line.startswith(b"# source: "))
    if os.path.basename(path) == "summary.json":
        summary = json.loads(data)
        for key in VOLATILE:
            summary.pop(key, None)
        data = json.dumps(summary, indent=1).encode()
    return hashlib.sha256(data).hexdigest()


def run_case(binary, work, name, scene, controller, overrides, plain_bullet=False):
    out = os.path.join(work, name + ("-plain" if plain_bullet else ""))
    cmd = [binary, "run", os.path.join(REPO, "scenes", scene + ".yaml"), "--controller", controller,
           "--quiet", "--out", out] + (["--plain-bullet"] if plain_bullet else [])
    for o in overrides:
        cmd += ["--set", o]
    status = subprocess.run(cmd, stdin=subprocess.DEVNULL).returncode
    if status not in (0, 3):  # 3: the run stopped early, its outputs are written all the same
        raise SystemExit(f"golden_outputs: {' '.join(cmd)} exited with {status}")
    return {f"{name}/{o}": digest(os.path.join(out, o))
            for o in OUTPUTS if os.path.exists(os.path.join(out, o))}


def read_table():
    table = {}
    with open(TABLE) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                sha, key = line.split()
                table[key] = sha
    return table


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="compare with the committed table")
    mode.add_argument("--write", action="store_true", help="regenerate the committed table")
    parser.add_argument("--binary", default=os.path.join(REPO, "build", "app", "regiontrack"),
                        help="the regiontrack binary (default: build/app/regiontrack)")
    parser.add_argument("--work", help="directory for the runs (default: a temporary one)")
    parser.add_argument("--fast-path-only", action="store_true",
                        help="skip the second run of each case as plain Bullet (the sanitizer "
                             "builds' ctest: half the time)")
    args = parser.parse_args()

    work = args.work or tempfile.mkdtemp(prefix="regiontrack-golden-")
    try:
        hashes = {}
        plain_differs = []  # outputs where plain Bullet and the fast path disagree
        for case in CASES:
            fast = run_case(args.binary, work, *case)
            if not args.fast_path_only:
                plain = run_case(args.binary, work, *case, plain_bullet=True)
                plain_differs += sorted(k for k in fast if plain.get(k) != fast[k])
            hashes.update(fast)
    finally:
        if not args.work:
            shutil.rmtree(work, ignore_errors=True)

    for k in plain_differs:
        print(f"golden_outputs: {k}: plain Bullet (--plain-bullet) differs from the fast path")
    if plain_differs:
        return 1
    if args.write:
        with open(TABLE, "w") as f:
            f.write("# SHA-256 of the shipped scenes' outputs (tools/golden_outputs.py --write).\n"
                    "# A changed line is a changed result: review it like code.\n")
            for key in sorted(hashes):
                f.write(f"{hashes[key]}  {key}\n")
        print(f"golden_outputs: wrote {len(hashes)} hashes to {os.path.relpath(TABLE, REPO)}")
        return 0

    table = read_table()
    changed = sorted(k for k in hashes if table.get(k) != hashes[k])
    missing = sorted(k for k in table if k not in hashes)
    for k in changed:
        print(f"golden_outputs: {k}: " + ("not in the table" if k not in table else "changed"))
    for k in missing:
        print(f"golden_outputs: {k}: in the table, not produced")
    if changed or missing:
        print(f"golden_outputs: {len(changed) + len(missing)} of {len(table)} outputs differ "
              "(tools/golden_outputs.py --write regenerates the table)")
        return 1
    print(f"golden_outputs: all {len(table)} outputs of {len(CASES)} runs match")
    return 0


if __name__ == "__main__":
    sys.exit(main())
