#!/usr/bin/python3
"""Plots of a Monte-Carlo study made by `regiontrack batch` (Debian's python3-matplotlib).

    tools/plot_study.py OUT_DIR [--format png pdf]

Reads OUT_DIR/runs.csv and OUT_DIR/summary.json and writes, as PNG and PDF, into OUT_DIR:
  metrics.{png,pdf}          box plots of every summary metric per controller
  histograms.{png,pdf}       the same metrics as overlaid histograms
  paired_peak_tau.{png,pdf}  peak input of the first controller against the second's on the
                             same draws (one point per run), coloured by the first sampled value
Metrics are taken over the runs that ran to the end (status success or failure), as in
summary.json.
"""
import argparse
import csv
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover
    sys.exit("plot_study.py needs matplotlib: apt-get install python3-matplotlib "
             "(and run it with /usr/bin/python3)")

METRICS = [
    ("peak_tau_norm", "peak |tau| (N)"),
    ("time_all_inside", "time all inside (s)"),
    ("min_sep_T", "min T-space separation"),
    ("min_clearance_world", "min world clearance (m)"),
    ("final_max_violation", "final max violation (m)"),
]
COMPLETED = ("success", "failure")


def number(text):
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def load(out_dir):
    with open(os.path.join(out_dir, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(out_dir, "runs.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    return summary, rows


def metric_values(rows, controller, key):
    values = []
    for r in rows:
        if r["controller"] == controller and r["status"] in COMPLETED:
            v = number(r.get(key))
            if v is not None:
                values.append(v)
    return values


def save(fig, out_dir, name, formats):
    for ext in formats:
        path = os.path.join(out_dir, f"{name}.{ext}")
        fig.savefig(path, dpi=150, bbox_inches="tight")
        print(path)
    plt.close(fig)


def plot_metrics(summary, rows, out_dir, formats):
    controllers = summary["controllers"]
    per = summary["per_controller"]
    labels = [f"{c}\n{100 * per[c]['success_rate']:.0f}% ok" for c in controllers]
    fig, axes = plt.subplots(1, len(METRICS), figsize=(3.2 * len(METRICS), 3.8))
    for ax, (key, title) in zip(axes, METRICS):
        data = [metric_values(rows, c, key) for c in controllers]
        if any(data):
            ax.boxplot([d if d else [math.nan] for d in data], labels=labels, showfliers=True)
        ax.set_title(title, fontsize=10)
        ax.tick_params(labelsize=8)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"study {summary['study']}: {summary['runs']} runs per controller")
    fig.tight_layout()
    save(fig, out_dir, "metrics", formats)

    fig, axes = plt.subplots(1, len(METRICS), figsize=(3.2 * len(METRICS), 3.2))
    for ax, (key, title) in zip(axes, METRICS):
        for c in controllers:
            values = metric_values(rows, c, key)
            if values:
                ax.hist(values, bins=min(30, max(5, len(values) // 5)), alpha=0.5, label=c)
        ax.set_title(title, fontsize=10)
        ax.tick_params(labelsize=8)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"study {summary['study']}")
    fig.tight_layout()
    save(fig, out_dir, "histograms", formats)


def plot_paired(summary, rows, out_dir, formats):
    controllers = summary["controllers"]
    if len(controllers) < 2:
        print("one controller: no paired plot")
        return
    a, b = controllers[0], controllers[1]
    sample_columns = [k for k in rows[0].keys() if "." in k] if rows else []
    colour_key = sample_columns[0] if sample_columns else None
    by_run = {}
    for r in rows:
        by_run.setdefault(r["run"], {})[r["controller"]] = r
    xs, ys, cs = [], [], []
    for run, pair in by_run.items():
        if a in pair and b in pair and all(pair[c]["status"] in COMPLETED for c in (a, b)):
            x, y = number(pair[b]["peak_tau_norm"]), number(pair[a]["peak_tau_norm"])
            if x is not None and y is not None:
                xs.append(x)
                ys.append(y)
                cs.append(number(pair[a].get(colour_key)) if colour_key else None)
    fig, ax = plt.subplots(figsize=(5, 4.5))
    if xs:
        colours = cs if colour_key and all(c is not None for c in cs) else None
        points = ax.scatter(xs, ys, c=colours, s=14, cmap="viridis", alpha=0.8)
        if colours is not None:
            fig.colorbar(points, ax=ax, label=colour_key)
        lo, hi = min(xs + ys), max(xs + ys)
        ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="equal")
        lower = sum(y < x for x, y in zip(xs, ys))
        ax.set_title(f"peak |tau| on the same draws: {a} lower in {lower}/{len(xs)}",
                     fontsize=10)
        ax.legend(fontsize=8)
    ax.set_xlabel(f"{b} peak |tau| (N)")
    ax.set_ylabel(f"{a} peak |tau| (N)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, out_dir, "paired_peak_tau", formats)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", help="a study's output directory (runs.csv, summary.json)")
    parser.add_argument("--format", nargs="+", default=["png", "pdf"], help="file types")
    args = parser.parse_args()
    try:
        summary, rows = load(args.out_dir)
    except OSError as e:
        sys.exit(f"error: {e}")
    plot_metrics(summary, rows, args.out_dir, args.format)
    plot_paired(summary, rows, args.out_dir, args.format)


if __name__ == "__main__":
    main()
