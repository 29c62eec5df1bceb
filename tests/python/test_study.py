"""rt.run_study equals `regiontrack batch`: the same runs.csv bytes, the rows as dicts; a bad
study file raises with the command line's message."""
import pytest

import regiontrack as rt
from conftest import ROOT, scene_path

STUDY = scene_path("studies/disturbance2d.yaml")


def test_study_from_python_equals_the_command_line(tmp_path, cli):
    # 2 draws x 2 controllers of 10 s (a shorter copy of the shipped study)
    with open(STUDY) as f:
        text = f.read()
    short = tmp_path / "d2.yaml"
    short.write_text(text.replace("duration: 60.0", "duration: 10.0")
                     .replace("../paper2d.yaml", scene_path("paper2d.yaml")))
    rows = rt.run_study(str(short), runs=2, jobs=2, out=str(tmp_path / "py"))
    result = cli("batch", str(short), "--runs", "2", "--jobs", "2", "--quiet", "--out",
                 str(tmp_path / "cli"))
    assert result.returncode == 0, result.stderr
    assert ((tmp_path / "py" / "runs.csv").read_bytes() ==
            (tmp_path / "cli" / "runs.csv").read_bytes())
    assert rows == rt.read_runs_csv(str(tmp_path / "cli" / "runs.csv"))
    assert len(rows) == 4
    assert {row["controller"] for row in rows} == {"proposed", "conventional"}
    assert all(isinstance(row["run"], int) for row in rows)
    # without out: the same rows, nothing left behind
    assert rt.run_study(str(short), runs=2, jobs=1) == rows


def test_bad_study_raises_the_command_lines_message(tmp_path, cli):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nbase: %s\nruns: 2\nseed: 1\ncontrollers: [proposed]\n"
                   "parameters:\n  disturbance.bound: {unifrom: [0, 1]}\n" %
                   scene_path("smoke.yaml"))
    with pytest.raises(rt.StudyInputError) as info:
        rt.run_study(str(bad), out=str(tmp_path / "out"))
    assert isinstance(info.value, ValueError) and info.value.exit_status == 2
    result = cli("batch", str(bad), "--out", str(tmp_path / "out2"))
    assert result.returncode == 2
    assert result.stderr.strip() == "error: " + str(info.value)
    assert str(bad) in str(info.value)
    assert not (tmp_path / "out").exists()
    with pytest.raises(ValueError):
        rt.run_study(str(bad), runs=0)
