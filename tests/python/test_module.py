"""The module's API: loading, running, stepping, numpy shapes and dtypes, outputs equal to the
command line's, exceptions carrying the command line's messages, frames."""
import csv
import json
import math
import os

import numpy as np
import pytest

import regiontrack as rt
from conftest import ROOT, scene_path

TIMESERIES_COLUMNS = ["t", "max_tau", "mean_tau", "max_violation", "max_row", "n_inside",
                      "n_inside_strict", "min_sep_T", "min_clearance_world", "max_s", "max_dzeta",
                      "max_tau_applied", "n_saturated"]
WALL_CLOCK = {"wall_seconds", "realtime_factor", "stage_seconds", "run_id"}  # not reproducible (run_id: one per run)


def without_wall_clock(summary):
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK}


def test_load_scene_with_overrides():
    scene = rt.load_scene(scene_path("paper2d.yaml"), overrides=["duration=5"])
    assert scene.name == "paper2d"
    assert scene.duration == 5.0
    assert scene.n_robots == 49 and scene.dim == 2
    assert scene.steps == round(5.0 / scene.dt)
    assert scene.controller == "proposed"
    assert "paper2d" in repr(scene)


def test_load_scene_string_equals_file():
    with open(scene_path("smoke.yaml")) as f:
        text = f.read()
    from_text = rt.load_scene_string(text)
    from_file = rt.load_scene(scene_path("smoke.yaml"))
    def body(scene):  # the resolved scene without its "# source:" comment line
        return [l for l in scene.resolved_yaml.splitlines() if not l.startswith("# source:")]
    assert body(from_text) == body(from_file)
    assert from_text.source == "<string>"


def test_scene_error_carries_the_command_lines_message(tmp_path, cli):
    bad = tmp_path / "bad.yaml"
    with open(scene_path("smoke.yaml")) as f:
        text = f.read()
    bad.write_text(text.replace("duration:", "durration:", 1))
    with pytest.raises(rt.SceneError) as info:
        rt.load_scene(str(bad))
    message = str(info.value)
    assert message.startswith(str(bad) + ":")
    assert "durration" in message
    result = cli("validate", str(bad))
    assert result.returncode == 2
    assert result.stderr.strip() == "error: " + message
    assert isinstance(info.value, ValueError)


def test_override_error_and_missing_file():
    with pytest.raises(rt.SceneError, match="controller.kg"):
        rt.load_scene(scene_path("smoke.yaml"), overrides=["controller.kg=1"])
    with pytest.raises(rt.SceneError, match="no_such_scene.yaml"):
        rt.load_scene("no_such_scene.yaml")
    with pytest.raises(rt.SceneError):
        rt.load_scene_string("robots: [1, 2", source="inline")
    with pytest.raises(TypeError):
        rt.run(42)


def test_a_number_beyond_the_world_bound_is_a_scene_error_not_a_crash():
    # a sphere at 1e300 loaded, and its run killed the interpreter in FCL's broadphase
    with open(scene_path("smoke.yaml")) as f:
        text = f.read()
    for obstacle, key in [("{shape: sphere, center: [1e300, 0], radius: 1.0}", "obstacles.0.center.0"),
                          ("{shape: sphere, center: [0, 1e160], radius: 1e160}", "obstacles.0.center.1")]:
        with pytest.raises(rt.SceneError) as info:
            rt.load_scene_string(text + "obstacles:\n  - " + obstacle + "\n", source="huge.yaml")
        message = str(info.value)
        assert message.startswith("huge.yaml:40:"), message
        assert key in message and "\u00b11e6 m" in message, message


def test_odd_bytes_in_a_mesh_error_are_escaped(tmp_path):
    # a mesh file whose bad tokens are an invalid UTF-8 byte and a NUL: SceneError (not
    # UnicodeDecodeError) with the bytes escaped and the message whole after the NUL
    with open(scene_path("gate3d.yaml")) as f:
        text = f.read()
    for token, escaped in ((b"\xff", "\\xff"), (b"1\x002", "1\\x002")):
        mesh = tmp_path / "odd.obj"
        mesh.write_bytes(b"v 0 0 0\nv 1 0 " + token + b"\n")
        scene = tmp_path / "odd.yaml"
        scene.write_text(text.replace("meshes/rock.obj", str(mesh)))
        with pytest.raises(rt.SceneError) as info:
            rt.load_scene(str(scene))
        message = str(info.value)
        assert escaped in message, message
        assert message.endswith("is not a finite number (" + str(mesh) + ":2)"), message


def test_run_returns_summary_json(tmp_path):
    scene = rt.load_scene(scene_path("smoke.yaml"))
    summary = rt.run(scene, out=str(tmp_path / "run"))
    with open(tmp_path / "run" / "summary.json") as f:
        written = json.load(f)
    assert list(summary.keys()) == list(written.keys())
    assert summary == written
    assert summary["completed"] is True and summary["steps"] == scene.steps
    assert without_wall_clock(rt.run(scene)) == without_wall_clock(summary)


def test_run_directory_equals_the_command_lines(tmp_path, cli):
    scene = rt.load_scene(scene_path("smoke.yaml"))
    rt.run(scene, out=str(tmp_path / "py"))
    result = cli("run", scene_path("smoke.yaml"), "--quiet", "--out", str(tmp_path / "cli"))
    assert result.returncode == 0, result.stderr
    for name in ("timeseries.csv", "robots.csv", "scene.resolved.yaml"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()


def test_stepping_arrays_and_metrics():
    scene = rt.load_scene(scene_path("smoke.yaml"), overrides=["duration=0.2"])
    sim = rt.Simulation(scene)
    n, dim = scene.n_robots, scene.dim
    for array in (sim.positions, sim.velocities, sim.tau):
        assert array.shape == (n, dim) and array.dtype == np.float64
    assert np.all(sim.tau == 0.0)
    assert sim.time == 0.0
    start = sim.positions.copy()
    steps = 0
    while sim.step():
        steps += 1
        assert sim.time == pytest.approx(sim.step_index * scene.dt, abs=0.0)
    steps += 1  # the last step returns False: the run has ended
    assert steps == scene.steps == sim.step_index
    assert not sim.step() and sim.step_index == scene.steps  # nothing more happens
    assert sim.finished and sim.stop_reason is None
    assert not np.array_equal(start, sim.positions)
    metrics = sim.metrics
    assert list(metrics.keys()) == TIMESERIES_COLUMNS
    assert metrics["t"] == pytest.approx(sim.time - scene.dt)
    assert metrics["max_tau"] == pytest.approx(np.max(np.linalg.norm(sim.tau, axis=1)), rel=1e-12)
    assert isinstance(metrics["n_inside"], int)
    # the arrays are copies: writing them changes nothing
    sim.positions[:] = 99.0
    assert not np.any(sim.positions == 99.0)


def test_metrics_columns_match_timeseries_csv(tmp_path):
    scene = rt.load_scene(scene_path("smoke.yaml"), overrides=["duration=0.1"])
    rt.run(scene, out=str(tmp_path / "run"))
    with open(tmp_path / "run" / "timeseries.csv") as f:
        header = next(csv.reader(f))
    assert header == TIMESERIES_COLUMNS


# one tree 0.5 m from the nearest robot: within the barrier's and the FCL monitor's reach at once
TREE_NEAR_THE_START = "obstacles=[{shape: sphere, center: [-9.9, 0.4], radius: 0.3}]"
# robots that touch (a weak, short-range collision potential) with the monitors checking every
# third step: collision_steps counts checked steps, not steps
TOUCHING_CHECK_EVERY_3 = ["duration=2", "monitor.check_every=3", "controller.k_p=0.001",
                          "controller.r=0.05", "controller.R=0.06"]


@pytest.mark.parametrize("name,overrides", [
    ("smoke.yaml", []),
    ("paper2d.yaml", ["duration=3"]),
    ("paper3d.yaml", ["duration=1"]),
    ("forest2d.yaml", ["duration=2", TREE_NEAR_THE_START]),
    ("gate3d.yaml", ["duration=1"]),
    ("paper2d.yaml", ["duration=2", "monitor.check_every=4"]),
    ("paper2d.yaml", TOUCHING_CHECK_EVERY_3),
])
def test_stepped_summary_equals_run(name, overrides, tmp_path):
    scene = rt.load_scene(scene_path(name), overrides=overrides)
    sim = rt.Simulation(scene, out=str(tmp_path / "stepped"))
    while sim.step():
        pass
    stepped = sim.summary()
    ran = rt.run(scene, out=str(tmp_path / "ran"))
    # the cases exercise what they are named for: obstacle figures and verdict, counted collisions
    if name in ("forest2d.yaml", "gate3d.yaml"):
        assert "min_clearance_obstacles_controller" in ran and "obstacle_collision_steps" in ran
    if TREE_NEAR_THE_START in overrides:
        assert ran["min_clearance_obstacles"] < 0.6
    if overrides is TOUCHING_CHECK_EVERY_3:
        assert 0 < ran["collision_steps"] < scene.steps / 3 + 1
    assert list(stepped.keys()) == list(ran.keys())
    assert without_wall_clock(stepped) == without_wall_clock(ran)
    # the same run directory as RunScene's, bit for bit
    for out in ("timeseries.csv", "robots.csv", "summary.json"):
        assert (tmp_path / "stepped" / out).exists()
    assert ((tmp_path / "stepped" / "timeseries.csv").read_bytes() ==
            (tmp_path / "ran" / "timeseries.csv").read_bytes())
    assert ((tmp_path / "stepped" / "robots.csv").read_bytes() ==
            (tmp_path / "ran" / "robots.csv").read_bytes())


def test_run_method_releases_and_finishes():
    scene = rt.load_scene(scene_path("smoke.yaml"), overrides=["duration=0.3"])
    sim = rt.Simulation(scene)
    sim.run()
    assert sim.finished and sim.step_index == scene.steps
    assert without_wall_clock(sim.summary()) == without_wall_clock(rt.run(scene))


def test_summary_while_running_says_so():
    scene = rt.load_scene(scene_path("smoke.yaml"))
    sim = rt.Simulation(scene)
    for _ in range(10):
        sim.step()
    summary = sim.summary()
    assert summary["completed"] is False and summary["success"] is False
    assert summary["steps"] == 10
    assert "has not ended" in summary["failure_reason"]


JUMP = """
name: jump
dim: 2
duration: 5.0
dt: 0.025
robots:
  layout: {type: list, positions: [[-0.35, 0.0], [0.35, 0.0]]}
  radius: 0.05
  mass: 1.0
  damping: 0.0
physics: {contacts: false}
region:
  rows: [{shape: ellipse, semi_axes: [0.1, 0.1]}]
controller: {k_g: 1.0, alpha: 1.0, k_p: 0.01, R: 0.6, r: 0.3, k_s: 40.0}
"""


def test_stopped_run_reports_its_reason():
    # two robots pulled together faster than the barrier band allows in one step
    # (tests/app/simulation_test.cpp, JumpingTheBarrierStopsTheRunWithAReason)
    scene = rt.load_scene_string(JUMP, source="jump.yaml")
    sim = rt.Simulation(scene)
    steps = 0
    while sim.step():
        steps += 1
    assert sim.step_index < scene.steps
    assert "safe distance" in sim.stop_reason
    assert not sim.step()
    summary = sim.summary()
    assert summary["completed"] is False and summary["success"] is False
    assert summary["failure_reason"].startswith("stopped: ")
    assert without_wall_clock(summary) == without_wall_clock(rt.run(scene))


def test_builtin_simulation_refuses_an_input():
    sim = rt.Simulation(rt.load_scene(scene_path("smoke.yaml")))
    with pytest.raises(ValueError, match="external_control=True"):
        sim.step(np.zeros((sim.scene.n_robots, sim.scene.dim)))


@pytest.mark.skipif(not rt._rt.has_render, reason="built without render/")
def test_render_frame_shape_and_content():
    scene = rt.load_scene(scene_path("paper2d.yaml"), overrides=["duration=1"])
    sim = rt.Simulation(scene)
    for _ in range(50):
        sim.step()
    image = rt.render_frame(sim, size=(320, 240))
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    # background, region fill and robots: many distinct colours, robots green or orange
    colours = np.unique(image.reshape(-1, 3), axis=0)
    assert len(colours) > 20
    green = np.all(np.abs(image.astype(int) - [44, 160, 44]) <= 12, axis=2)
    orange = np.all(np.abs(image.astype(int) - [255, 127, 14]) <= 12, axis=2)
    assert green.sum() + orange.sum() > 49 * 4
    with pytest.raises(ValueError):
        rt.render_frame(sim, size=(8, 8))


@pytest.mark.skipif(not rt._rt.has_render, reason="built without render/")
def test_render_frame_draws_the_obstacles():
    # forest2d's 14 circles in the obstacle colour (render/frame.h palette::kObstacleFill)
    sim = rt.Simulation(rt.load_scene(scene_path("forest2d.yaml"), overrides=["duration=1"]))
    image = rt.render_frame(sim, size=(320, 240))
    brown = np.all(np.abs(image.astype(int) - [140, 86, 75]) <= 1, axis=2)
    assert brown.sum() > 14 * 20
    plain = rt.render_frame(rt.Simulation(rt.load_scene(scene_path("paper2d.yaml"),
                                                        overrides=["duration=1"])), size=(320, 240))
    assert np.all(np.abs(plain.astype(int) - [140, 86, 75]) <= 1, axis=2).sum() == 0


def test_shipped_scenes_dir():
    scenes = rt.shipped_scenes_dir()
    assert os.path.isfile(os.path.join(scenes, "paper2d.yaml"))
    assert rt.load_scene(os.path.join(scenes, "smoke.yaml")).name == "smoke"
