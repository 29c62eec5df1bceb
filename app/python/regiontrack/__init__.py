"""regiontrack from Python: load scenes, run them, step a simulation, bring your own controller.

    import regiontrack as rt
    scene = rt.load_scene("scenes/paper2d.yaml", overrides=["duration=5"])
    summary = rt.run(scene, out="runs/p")          # dict: the keys of summary.json
    sim = rt.Simulation(scene)
    while sim.step():
        pass
    sim.summary()

Bring your own controller: ``sim = rt.Simulation(scene, external_control=True)``; then
``sim.control()`` is the built-in law's input for the current state (N, dim), not applied, and
``sim.step(tau)`` applies any input of shape (N, dim) through the same plant, monitors and
metrics.

Errors: a bad scene raises :class:`SceneError` (a ValueError) whose text is what the command
line prints, ``file:line:column: key.path: rule``; a bad argument raises ValueError; anything
else RuntimeError. The README's "Python" section documents every call.
"""
import csv as _csv
import json as _json
import os as _os
import shutil as _shutil
import tempfile as _tempfile

from . import _regiontrack as _rt

__all__ = [
    "Scene", "SceneError", "Simulation", "StudyError", "load_scene", "load_scene_string", "run",
    "run_study", "render_frame", "shipped_scenes_dir", "__version__",
]

__version__ = _rt.version
#: the most threads one process may ask for (Simulation's threads, run_study's jobs): the
#: command line's bound of ``batch --jobs``, 4 x the cores
max_threads = _rt.max_threads
Scene = _rt.Scene
SceneError = _rt.SceneError
has_external_control = _rt.has_external_control


class StudyError(RuntimeError):
    """A study that `regiontrack batch` refuses (bad study file: also a ValueError subclass
    is raised for that, see run_study) or that fails on I/O. `exit_status` is the command
    line's."""

    def __init__(self, message, exit_status):
        super().__init__(message)
        self.exit_status = exit_status


class StudyInputError(StudyError, ValueError):
    """A bad study file or option (the command line's exit status 2)."""


def shipped_scenes_dir():
    """The directory of the shipped scenes (source tree or installed share/regiontrack/scenes),
    or REGIONTRACK_SCENES when set (ValueError when it does not name them)."""
    named = _os.environ.get("REGIONTRACK_SCENES")
    if named is not None:  # when set, it must be right (never passed over in silence)
        if _os.path.isfile(_os.path.join(named, "paper2d.yaml")):
            return _os.path.normpath(named)
        raise ValueError("environment variable REGIONTRACK_SCENES=%r: must name the directory "
                         "of the shipped scenes (it has no paper2d.yaml; unset it for the "
                         "default)" % named)
    here = _os.path.dirname(_os.path.abspath(__file__))
    # installed: P/lib/python3/dist-packages/regiontrack -> P/share/regiontrack/scenes
    for candidate in (_os.path.join(here, "..", "..", "..", "..", "share", "regiontrack",
                                    "scenes"),
                      _os.path.join(here, "..", "..", "scenes"),
                      _os.path.join(_rt.source_dir, "scenes")):
        if _os.path.isfile(_os.path.join(candidate, "paper2d.yaml")):
            return _os.path.normpath(candidate)
    raise FileNotFoundError("the shipped scenes were not found; set REGIONTRACK_SCENES")


def load_scene(path, overrides=()):
    """Loads and validates a scene file; `overrides` are "key.path=value" strings (the
    command line's --set). Raises SceneError."""
    return _rt.load_scene(_os.fspath(path), list(overrides))


def load_scene_string(text, overrides=(), source="<string>"):
    """Loads a scene from YAML text; `source` names it in errors. Raises SceneError."""
    return _rt.load_scene_string(text, list(overrides), source)


def _thread_count(name, value, error=ValueError):
    """`value` as an int in [0, max_threads] (0: every core), else `error` naming `name`."""
    count = int(value)
    if not 0 <= count <= max_threads:
        raise error("%s must be an integer in [0, %d] (0: every core; at most max_threads, the "
                    "bound of `regiontrack batch --jobs`), not %d" % (name, max_threads, count))
    return count


def _as_scene(scene):
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, _os.PathLike)):
        return load_scene(scene)
    raise TypeError("expected a regiontrack.Scene or a scene path, not %s" % type(scene).__name__)


def run(scene, out=None, robots_csv=True):
    """Runs a scene to its end as `regiontrack run` does and returns its summary: a dict with
    exactly the keys of summary.json. With `out`, writes the run directory there."""
    scene = _as_scene(scene)
    return _json.loads(_rt.run_json(scene, None if out is None else _os.fspath(out), robots_csv))


def _number(text):
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_runs_csv(path):
    """runs.csv as a list of dicts: numbers as int or float, empty fields as None."""
    with open(path, newline="") as f:
        return [{k: _number(v) for k, v in row.items()} for row in _csv.DictReader(f)]


def run_study(path, runs=None, jobs=0, out=None, resume=False):
    """Runs a Monte-Carlo study as `regiontrack batch` does and returns the rows of its
    runs.csv (list of dicts, numbers converted). With `out` the study's directory is kept
    there (runs.csv, summary.json, journal.jsonl, ...); without, a temporary one is removed.
    Raises StudyInputError (a ValueError) for a bad study file or option, StudyError
    otherwise, with the text the command line prints."""
    if runs is not None and int(runs) < 1:
        raise StudyInputError("runs must be >= 1", 2)
    jobs = _thread_count("jobs", jobs, lambda message: StudyInputError(message, 2))
    temporary = None
    if out is None:
        temporary = _tempfile.mkdtemp(prefix="regiontrack-study-")
        out = _os.path.join(temporary, "study")
    try:
        status, errors = _rt.run_study(_os.fspath(path), None if runs is None else int(runs),
                                       jobs, _os.fspath(out), bool(resume))
        message = errors.strip()
        if message.startswith("error: "):
            message = message[len("error: "):]
        if status == 2:
            raise StudyInputError(message, status)
        if status != 0:
            raise StudyError(message or "regiontrack batch failed (exit status %d)" % status,
                             status)
        return read_runs_csv(_os.path.join(out, "runs.csv"))
    finally:
        if temporary is not None:
            _shutil.rmtree(temporary, ignore_errors=True)


class Simulation(_rt.Simulation):
    """A closed-loop simulation stepped from Python.

    Simulation(scene, external_control=False, out=None, robots_csv=True, threads=0)

    step()      one step with the built-in law; False once the run has ended or stopped
    step(tau)   with external_control=True: apply tau, shape (N, dim), through the same plant
    control()   the built-in law's input for the current state (N, dim); applies nothing
    run()       steps to the end (built-in law) without holding the GIL
    time, positions, velocities   the current state x(time), v(time), numpy (N, dim) float64
    tau         the input applied over the last step, (N, dim)
    metrics     dict: the timeseries.csv columns of the last step (its "t" is time - dt)
    terms()     dict of the built-in law's terms where it was last evaluated (after control():
                the current state; after step(): the step's start): s, xdot_r, xddot_r,
                dzeta, T (N, dim), theta_hat (N, 2: mass, damping estimates), beta_hat (N,)
    summary()   dict as summary.json (so far, while the run has not ended)
    stop_reason why the run stopped, or None
    With `out`, the run directory (CSV files, summary.json) is written as the run goes.

    threads is at most max_threads. One call at a time: a call while another thread's call on
    the same Simulation is under way (run() releases the GIL) raises RuntimeError. The first
    error of a step (a full disk under `out`) ends the run: every later step(), run() and
    control() raises the same error and advances nothing; `finished` is then True.
    """

    def __init__(self, scene, external_control=False, out=None, robots_csv=True, threads=0):
        super().__init__(_as_scene(scene), bool(external_control),
                         None if out is None else _os.fspath(out), bool(robots_csv),
                         _thread_count("threads", threads))

    def summary(self):
        return _json.loads(self.summary_json())

    def __repr__(self):
        try:
            where = "t = %g s, step %d of %d" % (self.time, self.step_index, self.scene.steps)
        except RuntimeError:  # a call from another thread is under way
            where = "busy in another thread"
        return "<regiontrack.Simulation %s: %s%s>" % (
            self.scene.name, where, ", external control" if self.external_control else "")


def render_frame(sim, size=(1280, 720)):
    """An off-screen frame (OSMesa) of the simulation's current state: numpy uint8 (H, W, 3),
    size = (width, height), the look of `regiontrack run --frames` without trails."""
    if not _rt.has_render:
        raise RuntimeError("this regiontrack was built without render/ (REGIONTRACK_BUILD_RENDER)")
    width, height = (int(v) for v in size)
    low, high = _rt.frame_side_range  # the command line's --size bound
    if not (low <= width <= high and low <= height <= high):
        raise ValueError("size must be (width, height), each an integer in [%d, %d] pixels, not "
                         "(%d, %d)" % (low, high, width, height))
    return sim.render_frame(width, height)
