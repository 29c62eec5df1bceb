"""Careless and hostile use of the module: thread counts beyond the command line's bounds, a
pool that cannot start, two threads on one Simulation, a huge frame, bad environment values,
an I/O error in the middle of a recorded run. Each raises a clear Python exception; none
crashes, hangs or keeps going."""
import os
import resource
import subprocess
import sys
import textwrap
import threading

import pytest

import regiontrack as rt
from conftest import ROOT, scene_path

STUDY = scene_path("studies/disturbance2d.yaml")


def eight_megabyte_stacks():
    """In a child before exec: threads get 8 MB stacks (the usual default, whatever the
    parent's stack limit), so that the address-space margins below hold a known few."""
    hard = resource.getrlimit(resource.RLIMIT_STACK)[1]
    soft = 8 << 20 if hard == resource.RLIM_INFINITY else min(8 << 20, hard)
    resource.setrlimit(resource.RLIMIT_STACK, (soft, hard))


def run_python(code, timeout=120, preamble=""):
    """Runs `preamble` and then `code` in a fresh interpreter (with this module on its path);
    its result."""
    return subprocess.run([sys.executable, "-c", preamble + textwrap.dedent(code)],
                          capture_output=True, text=True, cwd=ROOT, timeout=timeout,
                          preexec_fn=eight_megabyte_stacks)


# the preamble of a child process whose address space is what it maps now plus EXTRA bytes
LIMIT_ADDRESS_SPACE = """
import resource
import regiontrack as rt
def limit_address_space(extra):
    with open("/proc/self/statm") as f:
        mapped = int(f.read().split()[0]) * resource.getpagesize()
    resource.setrlimit(resource.RLIMIT_AS, (mapped + extra, mapped + extra))
"""


def short_study(tmp_path):
    with open(STUDY) as f:
        text = f.read()
    path = tmp_path / "d2.yaml"
    path.write_text(text.replace("duration: 60.0", "duration: 1.0")
                    .replace("../paper2d.yaml", scene_path("paper2d.yaml")))
    return path


# --- thread counts -----------------------------------------------------------------------------

def test_threads_and_jobs_have_the_command_lines_bound(tmp_path, cli):
    scene = rt.load_scene(scene_path("smoke.yaml"))
    assert rt.max_threads >= 4
    for bad in (rt.max_threads + 1, 5000, -1):
        with pytest.raises(ValueError, match=r"threads must be an integer in \[0, %d\]"
                           % rt.max_threads):
            rt.Simulation(scene, threads=bad)
        with pytest.raises(rt.StudyInputError, match=r"jobs must be an integer in \[0, %d\]"
                           % rt.max_threads):
            rt.run_study(str(short_study(tmp_path)), runs=1, jobs=bad)
    rt.Simulation(scene, threads=rt.max_threads)  # the bound itself is allowed
    # the same bound as `regiontrack batch --jobs`
    result = cli("batch", str(short_study(tmp_path)), "--jobs", str(rt.max_threads + 1),
                 "--out", str(tmp_path / "cli"))
    assert result.returncode == 2
    assert "[1, %d]" % rt.max_threads in result.stderr


def test_a_pool_that_cannot_start_raises_instead_of_hanging(tmp_path):
    # a study's workers need a stack each; with 24 MB of address space to spare, not all of
    # max_threads 8 MB stacks fit: the pool stops the threads it started and raises
    result = run_python(preamble=LIMIT_ADDRESS_SPACE, code="""
    study = %r
    limit_address_space(24 << 20)
    try:
        rt.run_study(study, runs=1, jobs=rt.max_threads)
    except rt.StudyError as e:
        print("raised:", e)
    """ % str(short_study(tmp_path)), timeout=60)
    assert result.returncode == 0, result.stderr
    assert "raised:" in result.stdout and "cannot start thread" in result.stdout, result.stdout


# --- one call at a time on one Simulation ------------------------------------------------------

def test_a_second_concurrent_call_raises_and_the_first_completes():
    scene = rt.load_scene(scene_path("paper2d.yaml"), overrides=["duration=4"])
    sim = rt.Simulation(scene)
    errors = []

    def run():
        try:
            sim.run()
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    first = threading.Thread(target=run)
    first.start()
    refused = []
    # while the first call runs (it releases the GIL), every other call is refused
    while first.is_alive() and len(refused) < 4:
        for call in (lambda: sim.step(), lambda: sim.run(), lambda: sim.positions,
                     lambda: sim.step_index):
            try:
                call()
            except RuntimeError as e:
                refused.append(str(e))
    first.join()
    assert not errors, errors
    assert len(refused) >= 4, "the run ended before a second call was tried"
    assert all("already running in another thread" in e for e in refused), refused
    # the first call ran undisturbed: every step once, to the end
    assert sim.finished
    assert sim.step_index == scene.steps
    assert "step %d of %d" % (scene.steps, scene.steps) in repr(sim)
    assert not sim.step()  # and the simulation is usable again


def test_two_threads_running_one_simulation_end_at_its_last_step():
    scene = rt.load_scene(scene_path("paper2d.yaml"), overrides=["duration=2"])
    sim = rt.Simulation(scene)
    outcomes = []

    def run():
        try:
            sim.run()
            outcomes.append("ran")
        except RuntimeError as e:
            outcomes.append(str(e))

    threads = [threading.Thread(target=run) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert "ran" in outcomes
    assert all(o == "ran" or "already running in another thread" in o for o in outcomes)
    assert sim.step_index == scene.steps


# --- frames ------------------------------------------------------------------------------------

@pytest.mark.skipif(not rt._rt.has_render, reason="built without render/")
def test_a_huge_frame_is_refused_before_anything_is_allocated():
    # under a 256 MB address-space margin, a 70000 x 70000 frame (19.6 GB) would fail with
    # MemoryError if it were allocated before the check
    result = run_python(preamble=LIMIT_ADDRESS_SPACE, code="""
    sim = rt.Simulation(rt.load_scene(%r))
    limit_address_space(256 << 20)
    for size in [(70000, 70000), (8193, 16), (16, 8193), (15, 100), (10**12, 10**12)]:
        for render in (lambda: rt.render_frame(sim, size=size),
                       lambda: sim.render_frame(*size)):
            try:
                render()
                print("rendered", size)
            except ValueError as e:
                assert "[16, 8192]" in str(e), e
            except (MemoryError, TypeError) as e:
                if size[0] < 2**31:
                    print("allocated", size, type(e).__name__, e)
    print("done")
    """ % scene_path("smoke.yaml"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "done", result.stdout


# --- environment -------------------------------------------------------------------------------

BAD_MEMORY_LIMITS = ["abc", "nan", "inf", "-inf", "-1", "0", "", " 1e9", "1e9 ", "1GB", "1e999"]


@pytest.mark.parametrize("value", BAD_MEMORY_LIMITS)
def test_a_bad_memory_limit_is_an_error_naming_the_variable(monkeypatch, value):
    monkeypatch.setenv("REGIONTRACK_MEMORY_LIMIT", value)
    with pytest.raises(ValueError) as raised:
        rt.load_scene(scene_path("smoke.yaml"))
    assert "REGIONTRACK_MEMORY_LIMIT='%s'" % value in str(raised.value)
    assert "finite number of bytes > 0" in str(raised.value)


def test_a_valid_memory_limit_is_used(monkeypatch):
    monkeypatch.setenv("REGIONTRACK_MEMORY_LIMIT", "1e9")
    rt.load_scene(scene_path("smoke.yaml"))
    monkeypatch.setenv("REGIONTRACK_MEMORY_LIMIT", "1000")  # 1 kB: no scene fits
    with pytest.raises(rt.SceneError, match="memory"):
        rt.load_scene(scene_path("smoke.yaml"))


@pytest.mark.parametrize("value", ["abc", "nan", "inf", "-1", ""])
def test_the_command_line_exits_2_on_a_bad_memory_limit(binary, tmp_path, value):
    env = dict(os.environ, REGIONTRACK_MEMORY_LIMIT=value)
    for args in (["validate", scene_path("smoke.yaml")],
                 ["run", scene_path("smoke.yaml"), "--out", str(tmp_path / "run")],
                 ["batch", str(short_study(tmp_path)), "--runs", "1", "--quiet", "--out",
                  str(tmp_path / "study")]):
        result = subprocess.run([binary, *args], capture_output=True, text=True, cwd=ROOT,
                                env=env, timeout=120)
        assert result.returncode == 2, (args, result.stderr)
        assert "REGIONTRACK_MEMORY_LIMIT='%s'" % value in result.stderr, result.stderr
        assert not (tmp_path / "run").exists() and not (tmp_path / "study").exists()


# --- an I/O error ends a recorded run ----------------------------------------------------------

def test_the_first_io_error_ends_a_recorded_run(tmp_path):
    # robots.csv grows past a 256 kB file-size limit (EFBIG, as a full disk's ENOSPC) within
    # the first second of paper2d
    result = run_python("""
    import resource, signal
    import regiontrack as rt
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    sim = rt.Simulation(rt.load_scene(%r), out=%r)
    resource.setrlimit(resource.RLIMIT_FSIZE, (256 << 10, 256 << 10))
    first = None
    while first is None:
        try:
            if not sim.step():
                break
        except RuntimeError as e:
            first = str(e)
    assert first is not None, "the run ended without an I/O error"
    print("first:", first)
    at = sim.step_index
    assert sim.finished
    for call in (sim.step, sim.run, sim.control, sim.step, sim.step):
        try:
            call()
            print("advanced")
        except RuntimeError as e:
            assert str(e) == first, (str(e), first)
    assert sim.step_index == at, (sim.step_index, at)
    print("done")
    """ % (scene_path("paper2d.yaml"), str(tmp_path / "run")))
    assert result.returncode == 0, result.stderr
    assert "robots.csv" in result.stdout and "File too large" in result.stdout, result.stdout
    assert result.stdout.strip().endswith("done"), result.stdout
    # no temporary is left, and no file of the run sits under a final name
    assert not any(name.startswith(".") and ".tmp-" in name
                   for name in os.listdir(tmp_path / "run"))
    assert not (tmp_path / "run" / "summary.json").exists()


def test_a_bad_scenes_directory_is_an_error_naming_the_variable(monkeypatch, tmp_path):
    for value in ("", str(tmp_path), str(tmp_path / "missing")):
        monkeypatch.setenv("REGIONTRACK_SCENES", value)
        with pytest.raises(ValueError, match="REGIONTRACK_SCENES=%r" % value):
            rt.shipped_scenes_dir()
    monkeypatch.setenv("REGIONTRACK_SCENES", scene_path(""))
    assert rt.shipped_scenes_dir() == os.path.normpath(scene_path(""))
