"""./study calibrate --low-fidelity on two smoke rig sizes: the smoke rigs are the low fidelity, the
quick profile redefined as slightly larger smoke rigs the high one; rounds commit each finished
high-fidelity run to the campaign folder, and after a kill and the loss of the results folder (a new
machine) the same command resumes from the committed runs without running them again."""
import json
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, study
from core import config, reference
from core.params import material_hash

SMOKE_BUCKET = "bucket = { length_mm = 125.0, width_mm = 60.0, height_mm = 100.0, fill_height_mm = 100.0, time_cap_s = 3.0 }"
SMOKE_ANCHOR = ("anchor = { cylinder_diameter_mm = 110.0, cylinder_height_mm = 85.0, fill_height_mm = 85.0, "
                "anchor_side_mm = 70.0, time_cap_s = 2.0 }")
LARGER = (  # the quick profile as smoke rigs 25 % (bucket) and 15 % (anchor) larger: the test's high fidelity
    (SMOKE_BUCKET, "bucket = { length_mm = 75.0, width_mm = 30.0, height_mm = 55.0, fill_height_mm = 55.0, "
                   "time_cap_s = 1.5, ke_stop_j_per_kg = 1e-3 }"),
    (SMOKE_ANCHOR, "anchor = { cylinder_diameter_mm = 80.0, cylinder_height_mm = 30.0, fill_height_mm = 30.0, "
                   "anchor_side_mm = 50.0, lift_speed_m_s = 0.1, lift_clearance_mm = 6.0, time_cap_s = 1.0, "
                   "ke_stop_j_per_kg = 1e-3 }"))
TABLE2 = ("--set", "cc_stat=0.169", "--set", "cc_roll=0.0045", "--set", "ca_stat=0.145", "--set", "ca_roll=0.1")


def test_two_fidelity_rounds_commit_runs_and_resume_on_a_new_machine(tmp_path, config_copy):
    cfg = config_copy(*LARGER)
    env = {"STUDY_RESULTS": str(tmp_path / "results"), "STUDY_CONFIG": str(cfg)}
    campaign = tmp_path / "campaign"
    low = study("calibrate", "--profile", "smoke", "--shape", "1", "--init", "3", "--budget", "3", "--jobs", "2",
                env=env)
    assert low.returncode == 0, low.stdout + low.stderr
    for rig in ("bucket", "anchor"):                                 # round 0: a committed high-fidelity point
        p = study("run-one", rig, "--profile", "quick", "--shape", "1", *TABLE2, "--out",
                  campaign / f"{rig}_table2_s1", env=env)
        assert p.returncode == 0, p.stdout + p.stderr
        reference.record(campaign / f"{rig}_table2_s1", material_hash(config.load(cfg)))   # as analyses.material_record
    args = ["calibrate", "--profile", "quick", "--shape", "1", "--low-fidelity", "smoke", "--campaign", str(campaign),
            "--budget", "4", "--batch", "1", "--jobs", "2"]
    proc = subprocess.Popen([str(ROOT / "study"), *args], env=dict(os.environ, **env), cwd=ROOT, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.time() + 900
    plan = campaign / "rounds.json"
    while not (plan.is_file() and len(json.loads(plan.read_text())["rounds"]) >= 2):   # round 1 done, 2 proposed
        assert time.time() < deadline and proc.poll() is None, proc.stdout.read() if proc.poll() is not None else ""
        time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGKILL)                              # the study and every YADE run it started
    proc.wait()
    first = sorted(p.name for p in campaign.glob("*_mf_r01_*") if (p / "result.json").is_file())
    assert first == ["anchor_s1_mf_r01_00", "bucket_s1_mf_r01_00"]   # committed as they finished
    for name in first:
        saved = np.load(campaign / name / "particles.npz")
        assert saved["centres"].shape == (len(saved["radii"]), 3) and (saved["radii"] > 0).all()
        assert "./study run-one" in (campaign / name / "command.txt").read_text()
    mtimes = {name: (campaign / name / "result.json").stat().st_mtime for name in first}
    shutil.rmtree(tmp_path / "results" / "quick")                    # a new machine: only the campaign folder is left
    p = study(*args, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "full-size round 1:" not in p.stdout                       # round 1 came from the committed runs
    assert {name: (campaign / name / "result.json").stat().st_mtime for name in first} == mtimes
    root = tmp_path / "results" / "quick" / "calibrate_mf"
    rounds = pd.read_csv(root / "rounds.csv")
    assert rounds["round"].tolist() == list(range(len(rounds))) and 3 <= rounds["points"].iloc[-1] <= 4
    plan = json.loads((campaign / "rounds.json").read_text())["rounds"]
    assert [r["round"] for r in plan] == list(range(1, len(rounds)))
    seeds = [s for r in plan for s in r["seeds"]]
    assert len(set(seeds)) == len(seeds)                             # every round point at a fresh seed
    made = sorted(p.name for p in campaign.glob("*_mf_r*") if (p / "result.json").is_file())
    assert len(made) == 2 * (rounds["points"].iloc[-1] - 1)          # every round run committed
    doc = json.loads((root / "calibrate.json").read_text())
    assert doc["low_fidelity"] == "smoke" and doc["cost_core_h"]["high_runs"] == 2 + len(made)
    assert set(doc["forms"]) == {"bucket_aor_deg", "anchor_aor_deg"}
    # the committed runs without rounds.json: the rounds are proposed again from the same runs, to the
    # same points, and every run is copied from its committed twin (same parameters and physics hash)
    shutil.rmtree(tmp_path / "results" / "quick")
    (campaign / "rounds.json").unlink()
    p = study(*args, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.count("runs copied from the committed runs") == len(rounds) - 1
    assert "to run" in p.stdout and all(line.endswith(" 0 to run") for line in p.stdout.splitlines() if "to run" in line)
    pd.testing.assert_frame_equal(pd.read_csv(root / "rounds.csv"), rounds)


@pytest.mark.parametrize("extra, key", [(("--low-fidelity", "quick"), "--low-fidelity"),
                                        (("--low-fidelity", "smoke", "--core-hours", "-1"), "--core-hours")])
def test_bad_two_fidelity_input_is_named_and_nothing_written(tmp_path, extra, key):
    env = {"STUDY_RESULTS": str(tmp_path / "results")}
    p = study("calibrate", "--profile", "quick", "--shape", "1", "--campaign", tmp_path / "campaign", *extra, env=env)
    assert p.returncode == 2 and key in p.stderr, p.stdout + p.stderr
    assert not (tmp_path / "campaign").exists() and not (tmp_path / "results" / "quick").exists()
