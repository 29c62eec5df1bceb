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

A study with a `sweep` is reported per cell: a table of success rates and peak inputs per cell
and controller (printed, and written as cells.md), the three figures above once per cell
(metrics-cell3.png, ...), and, when one key is swept,
  success_vs_<key>.{png,pdf}  success rate against the swept value, one line per controller
                              (Wilson 95% intervals), beside the median peak |tau| [p5, p95]
A null swept value is the key absent (for robots.max_force: unlimited).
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


def plot_metrics(summary, rows, out_dir, formats, suffix="", title=""):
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
    fig.suptitle(f"study {summary['study']}{title}: {summary['runs']} runs per controller")
    fig.tight_layout()
    save(fig, out_dir, "metrics" + suffix, formats)

    fig, axes = plt.subplots(1, len(METRICS), figsize=(3.2 * len(METRICS), 3.2))
    for ax, (key, title) in zip(axes, METRICS):
        for c in controllers:
            values = metric_values(rows, c, key)
            if values:
                ax.hist(values, bins=min(30, max(5, len(values) // 5)), alpha=0.5, label=c)
        ax.set_title(title, fontsize=10)
        ax.tick_params(labelsize=8)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"study {summary['study']}{title}")
    fig.tight_layout()
    save(fig, out_dir, "histograms" + suffix, formats)


def plot_paired(summary, rows, out_dir, formats, suffix="", sweep_keys=()):
    controllers = summary["controllers"]
    if len(controllers) < 2:
        print("one controller: no paired plot")
        return
    a, b = controllers[0], controllers[1]
    sample_columns = ([k for k in rows[0].keys() if "." in k and k not in sweep_keys]
                      if rows else [])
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
    save(fig, out_dir, "paired_peak_tau" + suffix, formats)


def value_label(value):
    """A swept value as text; null is the key absent."""
    if value is None:
        return "absent"
    if isinstance(value, float) and value.is_integer():
        return f"{value:g}"
    return json.dumps(value) if not isinstance(value, str) else value


def wilson(successes, n, z=1.959963984540054):
    """The Wilson score 95% interval of a success rate."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def cell_table(summary):
    """Markdown: one row per cell, per controller its success rate and peak |tau| median."""
    keys = [axis["key"] for axis in summary["sweep"]]
    controllers = summary["controllers"]
    head = "| " + " | ".join(keys) + " | " + " | ".join(
        f"{c} success | {c} peak \\|tau\\| p50 [p5, p95]" for c in controllers) + " |"
    lines = [head, "|" + "---|" * (len(keys) + 2 * len(controllers))]
    for cell in summary["cells"]:
        fields = [value_label(cell["values"][k]) for k in keys]
        for c in controllers:
            e = cell["per_controller"][c]
            fields.append(f"{100 * e['success_rate']:.0f}% ({e['successes']}/{e['runs']})")
            m = e["metrics"]["peak_tau_norm"]
            fields.append(f"{m['p50']:.1f} [{m['p5']:.1f}, {m['p95']:.1f}] N"
                          if m["n"] else "-")
        lines.append("| " + " | ".join(fields) + " |")
    return "\n".join(lines) + "\n"


def plot_sweep(summary, out_dir, formats):
    """Success rate (and peak input) against the one swept value, a line per controller."""
    axis = summary["sweep"][0]
    key = axis["key"]
    labels = [value_label(v) for v in axis["values"]]
    if key == "robots.max_force":
        labels = ["unlimited" if v is None else value_label(v) for v in axis["values"]]
    xs = list(range(len(labels)))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    n_controllers = len(summary["controllers"])
    for i, c in enumerate(summary["controllers"]):
        shifted = [x + 0.05 * (i - (n_controllers - 1) / 2) for x in xs]  # overlapping lines
        rates, lows, highs, p50, p5, p95 = [], [], [], [], [], []
        for cell in summary["cells"]:
            e = cell["per_controller"][c]
            lo, hi = wilson(e["successes"], e["runs"])
            rates.append(100 * e["success_rate"])
            lows.append(max(0.0, 100 * e["success_rate"] - 100 * lo))
            highs.append(max(0.0, 100 * hi - 100 * e["success_rate"]))
            m = e["metrics"]["peak_tau_norm"]
            ok = m["n"] > 0
            p50.append(m["p50"] if ok else math.nan)
            p5.append(m["p50"] - m["p5"] if ok else math.nan)
            p95.append(m["p95"] - m["p50"] if ok else math.nan)
        ax.errorbar(shifted, rates, yerr=[lows, highs], marker="o", capsize=3, label=c)
        bx.errorbar(shifted, p50, yerr=[p5, p95], marker="o", capsize=3, label=c)
    ax.axhline(95, color="k", lw=0.8, ls=":", label="95%")
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(-3, 103)
    bx.set_ylabel("peak |tau| median [p5, p95] (N)")
    for a in (ax, bx):
        a.set_xticks(xs)
        a.set_xticklabels(labels)
        a.set_xlabel(key)
        a.grid(alpha=0.3)
    ax.legend(fontsize=8)
    runs = summary["runs"]
    fig.suptitle(f"study {summary['study']}: {runs} paired draws per cell "
                 "(the same draws in every cell; Wilson 95% intervals)")
    fig.tight_layout()
    save(fig, out_dir, "success_vs_" + key.replace(".", "_"), formats)


def plot_cells(summary, rows, out_dir, formats):
    keys = [axis["key"] for axis in summary["sweep"]]
    table = cell_table(summary)
    print(table, end="")
    path = os.path.join(out_dir, "cells.md")
    with open(path, "w") as f:
        f.write(table)
    print(path)
    if len(keys) == 1:
        plot_sweep(summary, out_dir, formats)
    for cell in summary["cells"]:
        index = str(cell["cell"])
        cell_rows = [r for r in rows if r.get("cell") == index]
        cell_summary = dict(summary, per_controller=cell["per_controller"])
        title = " (" + ", ".join(f"{k} = {value_label(cell['values'][k])}" for k in keys) + ")"
        plot_metrics(cell_summary, cell_rows, out_dir, formats, f"-cell{index}", title)
        plot_paired(cell_summary, cell_rows, out_dir, formats, f"-cell{index}", keys)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", help="a study's output directory (runs.csv, summary.json)")
    parser.add_argument("--format", nargs="+", default=["png", "pdf"], help="file types")
    args = parser.parse_args()
    try:
        summary, rows = load(args.out_dir)
    except OSError as e:
        sys.exit(f"error: {e}")
    if "cells" in summary:
        plot_cells(summary, rows, args.out_dir, args.format)
        return
    plot_metrics(summary, rows, args.out_dir, args.format)
    plot_paired(summary, rows, args.out_dir, args.format)


if __name__ == "__main__":
    main()
