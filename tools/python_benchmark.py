#!/usr/bin/env python3
"""The cost of stepping from Python against the command line, on paper2d (49 robots, dt 1 ms).

    tools/python_benchmark.py [--duration 20] [--repeat 3] [--binary build/app/cli/regiontrack]

Each variant runs the same scene (no per-robot CSV, no output directory for the module) and
reports the median wall and CPU time of --repeat runs, the real-time factor (wall) and the CPU
cost per step:
  cli            regiontrack run --duration D --no-robots-csv --quiet (process, incl. writing
                 timeseries.csv and summary.json)
  rt.run         rt.run(scene): the whole loop in C++ (the GIL released)
  step loop      while sim.step(): pass
  step + state   the loop also reads sim.positions and sim.velocities (numpy copies) every step
  own control    external control: sim.step(sim.control()) (when this build has it)
"""
import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cpu_seconds():
    """CPU time of this process and its finished children (user + system), s."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def measure(fn, repeat):
    """Median wall and CPU seconds of `repeat` calls (CPU time is the steadier figure on a
    shared machine), and every wall time."""
    walls, cpus = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), cpu_seconds()
        fn()
        walls.append(time.perf_counter() - start)
        cpus.append(cpu_seconds() - start_cpu)
    return statistics.median(walls), statistics.median(cpus), walls


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--repeat", type=int, default=3)
    default_binary = os.path.join(ROOT, "build", "app", "cli", "regiontrack")
    if not os.path.isfile(default_binary):
        default_binary = os.path.join(ROOT, "build", "app", "regiontrack")
    parser.add_argument("--binary", default=default_binary)
    args = parser.parse_args()
    import regiontrack as rt

    scene_file = os.path.join(ROOT, "scenes", "paper2d.yaml")
    scene = rt.load_scene(scene_file, overrides=["duration=%g" % args.duration])
    steps = scene.steps

    def cli():
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([args.binary, "run", scene_file, "--duration", str(args.duration),
                            "--no-robots-csv", "--quiet", "--out", out], check=True)

    def run():
        rt.run(scene)

    def loop():
        sim = rt.Simulation(scene)
        while sim.step():
            pass

    def loop_state():
        sim = rt.Simulation(scene)
        while sim.step():
            sim.positions
            sim.velocities

    def own():
        sim = rt.Simulation(scene, external_control=True)
        while sim.step(sim.control()):
            pass

    variants = [("cli", cli), ("rt.run", run), ("step loop", loop), ("step + state", loop_state)]
    if rt.has_external_control:
        variants.append(("own control", own))
    print("paper2d, %d robots, %g s at dt = %g s (%d steps), median of %d" %
          (scene.n_robots, args.duration, scene.dt, steps, args.repeat))
    print("%-14s %9s %9s %10s %13s   %s" % ("variant", "wall (s)", "CPU (s)", "real time",
                                          "CPU us/step", "all walls (s)"))
    for name, fn in variants:
        wall, cpu, walls = measure(fn, args.repeat)
        print("%-14s %9.3f %9.3f %9.1fx %13.1f   %s" % (name, wall, cpu, args.duration / wall,
                                                     1e6 * cpu / steps,
                                                     " ".join("%.3f" % w for w in walls)))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
