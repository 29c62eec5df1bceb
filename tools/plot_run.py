#!/usr/bin/python3
"""Draw the paper's figures for one or more regiontrack run directories (PNG and PDF).

    tools/plot_run.py RUN_DIR [RUN_DIR2 ...] [--out DIR]

Figures: robot trajectories with the region at several instants (the first run), max and mean
|tau_i(t)| over time with every run on one axis (and the applied, saturated input when the scene
has robots.max_force) (the paper's reduced-input claim when the runs
are the two controllers on one scene), max region violation over time, minimum T-space
separation with the safe distance r, and the adaptive estimates theta_hat and beta_hat.
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    return reader.fieldnames, rows


def column(rows, key):
    return [float(r[key]) for r in rows]


class Run:
    def __init__(self, path):
        self.path = path
        with open(os.path.join(path, "summary.json")) as f:
            self.summary = json.load(f)
        _, self.timeseries = read_csv(os.path.join(path, "timeseries.csv"))
        robots = os.path.join(path, "robots.csv")
        self.robots = read_csv(robots)[1] if os.path.exists(robots) else []
        outline = os.path.join(path, "region.csv")
        self.outline = read_csv(outline)[1] if os.path.exists(outline) else []
        self.label = f"{self.summary['controller']} ({self.summary['scene']})"

    def per_robot(self, key):
        """{robot id: (times, values)} from robots.csv."""
        out = {}
        for r in self.robots:
            t, i = float(r["t"]), int(r["id"])
            out.setdefault(i, ([], []))
            out[i][0].append(t)
            out[i][1].append(float(r[key]))
        return out


def save(fig, out_dir, name):
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out_dir, f"{name}.{ext}"), dpi=150, bbox_inches="tight")
    plt.close(fig)
    print(os.path.join(out_dir, name + ".png"))


def plot_trajectories(run, out_dir):
    if not run.robots:
        return
    fig, ax = plt.subplots(figsize=(8, 6))
    xs, ys = run.per_robot("x"), run.per_robot("y")
    for i in xs:
        ax.plot(xs[i][1], ys[i][1], lw=0.6, color="tab:blue", alpha=0.6)
        ax.plot(xs[i][1][0], ys[i][1][0], "o", ms=2.5, color="tab:gray")
        ax.plot(xs[i][1][-1], ys[i][1][-1], "o", ms=3, color="tab:green")
    # region boundary at the sampled instants, darker later
    times = sorted({float(r["t"]) for r in run.outline})
    for k, t in enumerate(times):
        shade = 0.3 + 0.7 * k / max(len(times) - 1, 1)
        for row in sorted({r["row"] for r in run.outline}):
            pts = [r for r in run.outline if float(r["t"]) == t and r["row"] == row]
            ax.plot(column(pts, "x"), column(pts, "y"), color=(0.8, 0.2, 0.1, shade), lw=1.2)
        if times:
            pts = [r for r in run.outline if float(r["t"]) == t]
            ax.annotate(f"t={t:.0f}s", (max(column(pts, "x")), max(column(pts, "y"))), fontsize=7,
                        color=(0.6, 0.1, 0.05))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    dim = run.summary["dim"]
    ax.set_title(f"{run.label}: trajectories" + (" (xy projection)" if dim == 3 else "")
                 + ", region at several instants")
    save(fig, out_dir, "trajectories")


def plot_input(runs, out_dir):
    fig, ax = plt.subplots(figsize=(8, 4))
    for run in runs:
        t = column(run.timeseries, "t")
        line, = ax.plot(t, column(run.timeseries, "max_tau"), lw=1.0,
                        label=f"{run.label}: max, peak {run.summary['peak_tau_norm']:.3g} N")
        ax.plot(t, column(run.timeseries, "mean_tau"), lw=1.0, ls="--", color=line.get_color(),
                label=f"{run.label}: mean")
        # actuator limit (robots.max_force): the applied input sat(tau) beside the commanded one
        limited = run.summary.get("saturated_fraction", 0.0) > 0.0
        if limited and "max_tau_applied" in run.timeseries[0]:
            ax.plot(t, column(run.timeseries, "max_tau_applied"), lw=1.5, ls=":",
                    color=line.get_color(),
                    label=f"{run.label}: max applied, peak {run.summary['peak_tau_applied']:.3g} N, "
                          f"saturated {100 * run.summary['saturated_fraction']:.1f}% of robot-steps")
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|tau_i| (N)")
    ax.set_title("Control input")
    ax.legend(fontsize=8)
    save(fig, out_dir, "input")


def plot_violation(runs, out_dir):
    fig, ax = plt.subplots(figsize=(8, 4))
    for run in runs:
        t = column(run.timeseries, "t")
        v = [max(x, 1e-6) for x in column(run.timeseries, "max_violation")]
        ax.plot(t, v, lw=1.0, label=run.label)
    tol = runs[0].summary["inside_tolerance"]
    ax.axhline(tol, color="k", ls=":", lw=1, label=f"inside tolerance {tol} m")
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("max world distance to region (m)")
    ax.set_title("Region violation")
    ax.legend(fontsize=8)
    save(fig, out_dir, "violation")


def plot_separation(runs, out_dir):
    fig, ax = plt.subplots(figsize=(8, 4))
    for run in runs:
        ax.plot(column(run.timeseries, "t"), column(run.timeseries, "min_sep_T"), lw=1.0,
                label=run.label)
    r = runs[0].summary["safe_distance_r"]
    ax.axhline(r, color="r", ls="--", lw=1, label=f"safe distance r = {r}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("min T-space distance")
    ax.set_title("Minimum separation (FCL monitor)")
    ax.legend(fontsize=8)
    save(fig, out_dir, "separation")


def plot_estimates(runs, out_dir):
    runs = [r for r in runs if r.robots]
    if not runs:
        return
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for run, style in zip(runs, ["-", "--", ":", "-."]):
        for ax, key, name in zip(axes, ["theta_hat_M", "theta_hat_eta", "beta_hat"],
                                 ["theta_hat M (kg)", "theta_hat eta (N s/m)", "beta_hat (N)"]):
            series = run.per_robot(key)
            for k, i in enumerate(sorted(series)):
                ax.plot(series[i][0], series[i][1], ls=style, lw=0.5, alpha=0.6,
                        color="tab:blue" if style == "-" else "tab:orange",
                        label=run.label if k == 0 else None)
            ax.set_ylabel(name)
    axes[0].set_title("Adaptive estimates (one line per robot)")
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t (s)")
    save(fig, out_dir, "estimates")


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run directories (regiontrack run --out)")
    parser.add_argument("--out", help="output directory (default: FIRST_RUN/figures)")
    args = parser.parse_args(argv)
    try:
        runs = [Run(p) for p in args.runs]
    except (OSError, KeyError, ValueError) as e:
        print(f"plot_run.py: cannot read a run directory: {e}", file=sys.stderr)
        return 2
    out_dir = args.out or os.path.join(args.runs[0], "figures")
    os.makedirs(out_dir, exist_ok=True)
    plot_trajectories(runs[0], out_dir)
    plot_input(runs, out_dir)
    plot_violation(runs, out_dir)
    plot_separation(runs, out_dir)
    plot_estimates(runs, out_dir)
    if len(runs) == 2:
        a, b = runs[0].summary["peak_tau_norm"], runs[1].summary["peak_tau_norm"]
        print(f"peak |tau|: {runs[0].label} {a:.4g} N, {runs[1].label} {b:.4g} N, ratio {a / b:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
