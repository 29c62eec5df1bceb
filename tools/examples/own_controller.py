#!/usr/bin/python3
"""Bring your own controller: the paper's law plus a term of your own, in Python, in
regiontrack's plant (Bullet with the true masses, damping and disturbances), monitors and
verdict; compared with the built-in law on paper2d.

    /usr/bin/python3 tools/examples/own_controller.py [--duration 40] [--k-d 2.0] [--k-e 10]
        [--out runs/own-controller] [--figure docs/figures/own_controller.png]

Two own laws, each the paper's law plus one term of ours:
    damping:  tau_i = tau_paper_i(x, v, t) - k_d v_i         (damping injection)
    sliding:  tau_i = tau_paper_i(x, v, t) - k_e s_i         (more sliding-mode gain)
where tau_paper is the built-in law's input for the current state (sim.control(): eq. (3) of
Fu, Lv and Yu 2023 with its adaptive estimates; docs/controller.md derives it) and
s_i = v_i - xdot_r_i its sliding variable at the same state (sim.terms()["s"]). Both runs see the same robots, masses,
damping, disturbances and start (same scene, same seed). Writes the two run directories (the
command line's files: summary.json, timeseries.csv, ...) and a figure (matplotlib).
"""
import argparse
import os
import sys

import numpy as np

import regiontrack as rt

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(scene, out, own_term=None, sample_every=100):
    """Steps a simulation to its end; own_term(sim) is added to the built-in law's input, or
    the built-in law is applied as is (own_term None). Returns per-step traces and the summary."""
    sim = rt.Simulation(scene, external_control=own_term is not None, out=out)
    trace = {"t": [], "max_tau": [], "n_inside": [], "max_violation": []}
    paths = [sim.positions]
    while True:
        if own_term is None:
            more = sim.step()
        else:
            more = sim.step(sim.control() + own_term(sim))   # the paper's law + our term
        m = sim.metrics
        for key in trace:
            trace[key].append(m[key])
        if sim.step_index % sample_every == 0 or not more:
            paths.append(sim.positions)
        if not more:
            break
    return {k: np.array(v) for k, v in trace.items()}, np.array(paths), sim.summary()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="s (default: the scene's)")
    parser.add_argument("--k-d", type=float, default=2.0, help="our damping gain, N s/m")
    parser.add_argument("--k-e", type=float, default=10.0,
                        help="our extra sliding gain, N s/m (the scene's k_s is 10)")
    parser.add_argument("--out", default=os.path.join("runs", "own-controller"))
    parser.add_argument("--figure", default=os.path.join(ROOT, "docs", "figures",
                                                        "own_controller.png"))
    args = parser.parse_args()
    if not rt.has_external_control:
        sys.exit("this regiontrack build has no external-control API")

    overrides = [] if args.duration is None else ["duration=%g" % args.duration]
    scene = rt.load_scene(os.path.join(ROOT, "scenes", "paper2d.yaml"), overrides=overrides)
    k_d, k_e = args.k_d, args.k_e

    def damping_injection(sim):
        return -k_d * sim.velocities        # (N, dim), N

    def more_sliding_gain(sim):
        return -k_e * sim.terms()["s"]      # s at the current state (control() just ran)

    laws = [("built-in", "built-in (paper's law)", None),
            ("damping", "paper - %g v" % k_d, damping_injection),
            ("sliding", "paper - %g s" % k_e, more_sliding_gain)]
    results = {}
    for name, label, term in laws:
        results[name] = (label,) + run(scene, os.path.join(args.out, name), term)

    keys = ["success", "time_all_inside", "peak_tau_norm", "peak_tau_time", "final_max_violation",
            "final_n_inside", "min_sep_T", "final_max_s", "collision_steps"]

    def fmt(v):
        return "%.4g" % v if isinstance(v, float) else str(v)
    print("paper2d, %d robots, %g s: the built-in law and two own laws" %
          (scene.n_robots, scene.duration))
    print("%-24s" % "" + "".join("%18s" % results[n][0] for n, _, _ in laws))
    for key in keys:
        print("%-24s" % key + "".join("%18s" % fmt(results[n][3][key]) for n, _, _ in laws))
    print("%-24s" % "mean_t max_i |tau_i|" +
          "".join("%18.4g" % np.mean(results[n][1]["max_tau"]) for n, _, _ in laws))
    print("run directories: " + ", ".join(os.path.join(args.out, n) for n, _, _ in laws))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not found (python3-matplotlib): no figure")
        return
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), constrained_layout=True)
    colours = {"built-in": "tab:blue", "damping": "tab:orange", "sliding": "tab:green"}
    ax = axes[0]
    for name, _, _ in laws:
        label, trace, paths, _ = results[name]
        for i in range(scene.n_robots):
            ax.plot(paths[:, i, 0], paths[:, i, 1], color=colours[name], lw=0.4, alpha=0.5)
        ax.plot(paths[-1, :, 0], paths[-1, :, 1], "o", ms=3, color=colours[name], label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("trajectories, final positions")
    ax.legend(loc="lower left", fontsize=8)
    for ax, key, ylabel, title in (
            (axes[1], "max_tau", "max_i |tau_i| (N)", "control input"),
            (axes[2], "n_inside", "robots inside (tolerance %g m)" % scene.inside_tolerance,
             "tracking")):
        for name, _, _ in laws:
            label, trace, _, _ = results[name]
            ax.plot(trace["t"], trace[key], color=colours[name], lw=0.8, label=label)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.legend(fontsize=8, loc="best")
    axes[1].set_yscale("log")
    axes[2].axhline(scene.n_robots, color="0.5", lw=0.6, ls="--")
    fig.suptitle("paper2d from Python: the paper's law and the paper's law plus a term of ours")
    os.makedirs(os.path.dirname(os.path.abspath(args.figure)), exist_ok=True)
    fig.savefig(args.figure, dpi=110)
    print("figure: %s" % args.figure)


if __name__ == "__main__":
    main()
