"""Bring your own controller: sim.control() is the built-in law's input and applies nothing;
sim.step(tau) applies any input through the same plant; applying sim.control() every step
reproduces the built-in run bit for bit; bad inputs raise, naming the robot."""
import math

import numpy as np
import pytest

import regiontrack as rt
from conftest import scene_path

WALL_CLOCK = {"wall_seconds", "realtime_factor", "stage_seconds", "run_id"}  # not reproducible (run_id: one per run)


def without_wall_clock(summary):
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK}


@pytest.mark.parametrize("name,overrides", [
    ("smoke.yaml", []),
    ("paper2d.yaml", ["duration=2"]),
    ("paper2d.yaml", ["duration=2", "controller.type=conventional"]),
    ("paper3d.yaml", ["duration=0.5"]),
])
def test_applying_control_reproduces_the_builtin_run_bit_for_bit(name, overrides, tmp_path):
    scene = rt.load_scene(scene_path(name), overrides=overrides)
    builtin = rt.Simulation(scene, out=str(tmp_path / "builtin"))
    external = rt.Simulation(scene, external_control=True, out=str(tmp_path / "external"))
    while True:
        tau = external.control()
        assert tau.shape == (scene.n_robots, scene.dim) and tau.dtype == np.float64
        more_external = external.step(tau)
        more_builtin = builtin.step()
        assert more_external == more_builtin
        assert external.time == builtin.time
        assert np.array_equal(external.positions, builtin.positions)
        assert np.array_equal(external.velocities, builtin.velocities)
        assert np.array_equal(external.tau, builtin.tau)
        assert external.metrics == builtin.metrics
        if not more_builtin:
            break
    assert external.step_index == scene.steps
    assert without_wall_clock(external.summary()) == without_wall_clock(builtin.summary())
    for out in ("timeseries.csv", "robots.csv"):
        assert ((tmp_path / "external" / out).read_bytes() ==
                (tmp_path / "builtin" / out).read_bytes())


def test_control_advances_nothing():
    scene = rt.load_scene(scene_path("smoke.yaml"))
    sim = rt.Simulation(scene, external_control=True)
    sim.step(sim.control())
    before = (sim.time, sim.positions, sim.velocities, sim.step_index)
    first = sim.control()
    second = sim.control()
    assert np.array_equal(first, second)
    assert (sim.time, sim.step_index) == (before[0], before[3])
    assert np.array_equal(sim.positions, before[1]) and np.array_equal(sim.velocities, before[2])


def test_an_own_input_goes_through_the_plant():
    # zero input: the robots start at rest, so only the disturbance moves them, and slowly
    scene = rt.load_scene(scene_path("smoke.yaml"), overrides=["duration=0.5"])
    sim = rt.Simulation(scene, external_control=True)
    start = sim.positions
    while sim.step(np.zeros((scene.n_robots, scene.dim))):
        pass
    assert np.all(sim.tau == 0.0)
    moved = np.linalg.norm(sim.positions - start, axis=1)
    # |tau_d| <= 0.3 N on 1.5 kg for 0.5 s: at most 0.5 a t^2 = 0.025 m
    assert np.all(moved <= 0.5 * 0.3 / 1.5 * 0.5 ** 2 + 1e-12)
    assert np.any(moved > 0.0)
    # a constant push of 1.5 N on robot 0 along x: it accelerates as M xdd + eta xd = F
    sim = rt.Simulation(scene, external_control=True)
    push = np.zeros((scene.n_robots, scene.dim))
    push[0, 0] = 1.5
    while sim.step(push):
        pass
    assert sim.positions[0, 0] - start[0, 0] > 0.1
    assert sim.summary()["peak_tau_norm"] == 1.5


def test_wrong_shape_raises():
    scene = rt.load_scene(scene_path("smoke.yaml"))
    sim = rt.Simulation(scene, external_control=True)
    for bad in (np.zeros((scene.n_robots, 3)), np.zeros((scene.n_robots + 1, 2)),
                np.zeros(scene.n_robots * 2)):
        with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
            sim.step(bad)
    with pytest.raises(ValueError, match="pass the input"):
        sim.step()
    assert sim.step_index == 0


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_raises_naming_the_robot(value):
    scene = rt.load_scene(scene_path("smoke.yaml"))
    sim = rt.Simulation(scene, external_control=True)
    tau = sim.control()
    tau[2, 1] = value
    with pytest.raises(ValueError, match="robot 2"):
        sim.step(tau)
    assert sim.step_index == 0
    assert sim.step(sim.control())  # still usable


def test_lists_are_accepted():
    scene = rt.load_scene(scene_path("smoke.yaml"))
    sim = rt.Simulation(scene, external_control=True)
    assert sim.step(sim.control().tolist())


def test_terms_are_those_of_the_current_state_after_control():
    scene = rt.load_scene(scene_path("smoke.yaml"))
    sim = rt.Simulation(scene, external_control=True)
    for _ in range(20):
        sim.step(sim.control())
    sim.control()
    terms = sim.terms()
    n, dim = scene.n_robots, scene.dim
    for key in ("s", "xdot_r", "xddot_r", "dzeta", "T"):
        assert terms[key].shape == (n, dim) and terms[key].dtype == np.float64
    assert terms["theta_hat"].shape == (n, 2) and terms["beta_hat"].shape == (n,)
    # s = xdot - xdot_r at the current state, exactly
    assert np.array_equal(terms["s"], sim.velocities - terms["xdot_r"])


def test_after_the_end_control_raises_and_step_returns_false():
    scene = rt.load_scene(scene_path("smoke.yaml"), overrides=["duration=0.05"])
    sim = rt.Simulation(scene, external_control=True)
    while sim.step(sim.control()):
        pass
    assert sim.finished and sim.step_index == scene.steps
    with pytest.raises(RuntimeError, match="ended"):
        sim.control()
    assert sim.step(np.zeros((scene.n_robots, scene.dim))) is False
    assert sim.step_index == scene.steps
