#!/usr/bin/python3
"""Bring your own controller: the paper's law plus a term of your own, in Python, in
regiontrack's plant (Bullet with the true masses, damping and disturbances), monitors and
verdict; compared with the built-in law on paper2d.

    /usr/bin/python3 tools/examples/own_controller.py [--duration 40] [--k-d 2.0]
        [--out runs/own-controller] [--figure docs/figures/own_controller.png]

The own law is   tau_i = tau_paper_i(x, v, t) - k_d v_i
where tau_paper is the built-in law's input for the current state (sim.control(): eq. (3) of
Fu, Lv and Yu 2023 with its adaptive estimates; see core/controller.h) and -k_d v_i is our
term: extra damping injection, which the paper's law does not need (it adapts to the unknown
damping) but which a user may want against overshoot. Both runs see the same robots, masses,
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
    parser.add_argument("--out", default=os.path.join("runs", "own-controller"))
    parser.add_argument("--figure", default=os.path.join(ROOT, "docs", "figures",
                                                        "own_controller.png"))
    args = parser.parse_args()
    if not rt.has_external_control:
        sys.exit("this regiontrack build has no external-control API")

    overrides = [] if args.duration is None else ["duration=%g" % args.duration]
    scene = rt.load_scene(os.path.join(ROOT, "scenes", "paper2d.yaml"), overrides=overrides)
    k_d = args.k_d

    def damping_injection(sim):
        return -k_d * sim.velocities    # (N, dim), N

    builtin, builtin_paths, builtin_summary = run(scene, os.path.join(args.out, "builtin"))
    own, own_paths, own_summary = run(scene, os.path.join(args.out, "own"), damping_injection)

    keys = ["success", "time_all_inside", "peak_tau_norm", "peak_tau_time", "final_max_violation",
            "final_n_inside", "min_sep_T", "final_max_s", "collision_steps"]
    print("paper2d, %d robots, %g s: built-in law vs the paper's law - %g v_i" %
          (scene.n_robots, scene.duration, k_d))
    print("%-22s %14s %14s" % ("", "built-in", "own"))
    for key in keys:
        def fmt(v):
            return "%.4g" % v if isinstance(v, float) else str(v)
        print("%-22s %14s %14s" % (key, fmt(builtin_summary[key]), fmt(own_summary[key])))
    mean_tau = [np.mean(r["max_tau"]) for r in (builtin, own)]
    print("%-22s %14.4g %14.4g" % ("mean over t of max|tau|", *mean_tau))
    print("run directories: %s/builtin, %s/own" % (args.out, args.out))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not found (python3-matplotlib): no figure")
        return
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), constrained_layout=True)
    colours = {"built-in": "tab:blue", "own": "tab:orange"}
    label_own = "own: paper - %g v" % k_d
    ax = axes[0]
    for name, r, paths in (("built-in", builtin, builtin_paths), ("own", own, own_paths)):
        for i in range(scene.n_robots):
            ax.plot(paths[:, i, 0], paths[:, i, 1], color=colours[name], lw=0.5, alpha=0.6)
        ax.plot(paths[-1, :, 0], paths[-1, :, 1], "o", ms=3, color=colours[name],
                label="built-in (paper's law)" if name == "built-in" else label_own)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("trajectories, final positions")
    ax.legend(loc="best", fontsize=8)
    ax = axes[1]
    ax.plot(builtin["t"], builtin["max_tau"], color=colours["built-in"], lw=0.8,
            label="built-in")
    ax.plot(own["t"], own["max_tau"], color=colours["own"], lw=0.8, label=label_own)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("max_i |tau_i| (N)")
    ax.set_yscale("log")
    ax.set_title("control input")
    ax.legend(fontsize=8)
    ax = axes[2]
    ax.plot(builtin["t"], builtin["n_inside"], color=colours["built-in"], label="built-in")
    ax.plot(own["t"], own["n_inside"], color=colours["own"], label=label_own)
    ax.axhline(scene.n_robots, color="0.5", lw=0.6, ls="--")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("robots inside (tolerance %g m)" % scene.inside_tolerance)
    ax.set_title("tracking")
    ax.legend(fontsize=8, loc="lower right")
    fig.suptitle("paper2d: the paper's law vs the paper's law plus damping injection, from Python")
    os.makedirs(os.path.dirname(os.path.abspath(args.figure)), exist_ok=True)
    fig.savefig(args.figure, dpi=110)
    print("figure: %s" % args.figure)


if __name__ == "__main__":
    main()
