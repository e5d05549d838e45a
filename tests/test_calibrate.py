"""./study calibrate on the smoke rigs: rounds through the runners, and a kill between rounds
resumes at its round without running a finished run again."""
import os
import signal
import subprocess
import time

import pandas as pd

from conftest import ROOT, study

ARGS = ("calibrate", "--profile", "smoke", "--shape", "1", "--init", "3", "--batch", "2", "--budget", "5",
        "--jobs", "1")


def test_calibrate_runs_rounds_and_resumes_after_a_kill(tmp_path):
    env = {"STUDY_RESULTS": str(tmp_path / "results")}
    root = tmp_path / "results" / "smoke" / "calibrate"
    proc = subprocess.Popen([str(ROOT / "study"), *ARGS], env=dict(os.environ, **env), cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.time() + 900
    while not list(root.glob("batch/*_r01.table")):          # round 0 done, round 1 proposed
        assert time.time() < deadline and proc.poll() is None
        time.sleep(0.5)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    first = {p.parent.name: p.stat().st_mtime for p in root.glob("runs/*_r00_*/result.json")}
    assert len(first) == 6                                   # 3 points x 2 rigs
    p = study(*ARGS, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "6 already done, 0 to run" in p.stdout            # round 0 again: nothing re-run
    for name, mtime in first.items():
        assert (root / "runs" / name / "result.json").stat().st_mtime == mtime
    rounds = pd.read_csv(root / "rounds.csv")
    assert rounds["round"].tolist() == list(range(len(rounds))) and rounds["points"].iloc[-1] <= 5
    assert len(list(root.glob("runs/*/result.json"))) == 2 * rounds["points"].iloc[-1]
