"""Paths the YADE children use: a results folder or run folder with a space works (yade-batch pastes
paths into a shell command); one YADE's table reader cannot read (non-ASCII) is refused by every
command at once, exit 2, naming it, before anything is written."""
import json
from pathlib import Path

import pandas as pd
import pytest

from conftest import study
from test_reliability import N_RUNS, SMALL

BAD = "résultats"             # YADE's table reader: UnicodeDecodeError


def test_a_results_path_with_a_space_runs_the_study(tmp_path, config_copy):
    results = tmp_path / "my results" / "a b"
    env = {"STUDY_CONFIG": str(config_copy(*SMALL)), "STUDY_RESULTS": str(results)}
    for step in ("design", "run", "collect"):
        p = study(step, "--profile", "smoke", "--jobs", "2", env=env) if step == "run" else \
            study(step, "--profile", "smoke", env=env)
        assert p.returncode == 0, step + p.stdout + p.stderr
    assert "not found" not in p.stderr
    assert len(pd.read_csv(results / "smoke" / "runs.csv")) == N_RUNS


def test_run_one_into_a_folder_with_a_space(tmp_path):
    """run-one's path (validate and the side studies run through it too)."""
    out = tmp_path / "one run" / "drop 1"
    p = study("run-one", "drop", "--profile", "smoke", "--out", out)
    assert p.returncode == 0, p.stdout + p.stderr
    assert json.loads((out / "result.json").read_text())["run_token"]


COMMANDS = [["check-config"], ["design"], ["run"], ["collect"], ["analyze"], ["validate"], ["report"],
            ["calibrate"], ["density"], ["fill-bias"], ["rig-check"], ["auger-assumptions"], ["crosscheck", "auger"],
            ["run-one", "drop", "--out", "{tmp}/ok"], ["bench", "--steps", "10"]]


@pytest.mark.parametrize("args", COMMANDS, ids=lambda a: a[0])
def test_a_results_path_yade_cannot_read_is_refused_by_every_command(tmp_path, args):
    bad = tmp_path / BAD
    p = study(*[a.format(tmp=tmp_path) for a in args], "--profile", "smoke", env={"STUDY_RESULTS": str(bad)})
    assert p.returncode == 2, p.stdout + p.stderr
    assert str(bad) in p.stderr and "ASCII" in p.stderr and "Traceback" not in p.stderr
    assert not bad.exists() and not (tmp_path / "ok").exists()


def test_a_run_folder_yade_cannot_read_is_refused(tmp_path):
    out = tmp_path / BAD
    p = study("run-one", "drop", "--profile", "smoke", "--out", out)
    assert p.returncode == 2 and "--out" in p.stderr and str(out) in p.stderr and "ASCII" in p.stderr
    assert not out.exists()


def test_a_project_path_yade_cannot_read_is_refused(monkeypatch, capsys):
    from cli import main
    from core import layout
    monkeypatch.setattr(layout, "ROOT", Path("/srv") / BAD / "corn-dem")
    assert main.main(["check-config", "--profile", "smoke"]) == 2
    err = capsys.readouterr().err
    assert "project folder" in err and f"/srv/{BAD}/corn-dem" in err and "ASCII" in err
