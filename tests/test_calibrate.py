"""./study calibrate on the smoke rigs: rounds through the runners, and a kill between rounds
resumes at its round without running a finished run again (resumed through Dask: both backends
share the run folders); the set check of the last round's calibrated set."""
import os
import signal
import subprocess
import time

import pandas as pd
import pytest

from conftest import ROOT, study
from core import config, jsonio
from core.layout import Paths
from core.names import FACTORS
from core.problem import CalibrationProblem
from core.study import Study
from doe import calibrate, sequential

ARGS = ("calibrate", "--profile", "smoke", "--shape", "1", "--init", "3", "--batch", "2", "--budget", "5",
        "--jobs", "1", "--check", "1")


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
    p = study(*ARGS, "--backend", "dask", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "6 already done, 0 to run" in p.stdout            # round 0 again: nothing re-run
    for name, mtime in first.items():
        assert (root / "runs" / name / "result.json").stat().st_mtime == mtime
    rounds = pd.read_csv(root / "rounds.csv")
    assert rounds["round"].tolist() == list(range(len(rounds))) and rounds["points"].iloc[-1] <= 5
    checked = jsonio.read_json(root / "calibrate.json")["set_check"]
    assert "[calibrate] set check:" in p.stdout and checked["checked"] <= 1
    assert len(list(root.glob("runs/*_s1_r??_*/result.json"))) == 2 * rounds["points"].iloc[-1]
    assert len(list(root.glob("runs/*_check_r*_00/result.json"))) == 2 * checked["checked"]


def test_seed_sd_is_fixed_at_the_first_start(tmp_path):
    cfg = config.load()
    top, root = tmp_path / "top", tmp_path / "top" / "calibrate"
    paper, quick = Study(cfg, "paper", Paths(top)), Study(cfg, "quick", Paths(top))
    sds, source = calibrate.seed_sd(paper, root)
    assert source.startswith("lab sd") and sds == {"bucket_aor_deg": cfg["lab"]["bucket_aor_sd_deg"],
                                                   "anchor_aor_deg": cfg["lab"]["anchor_aor_sd_deg"]}
    (top / "analysis").mkdir()
    jsonio.write_json(top / "analysis" / "calibration.json",
                      {"noise": {"bucket_aor_deg": {"sd": 0.7}, "anchor_aor_deg": {"sd": 4.0}}})
    again, source = calibrate.seed_sd(paper, root)        # a resume after ./study analyze
    assert again == sds and "fixed at the first start" in source
    fresh, source = calibrate.seed_sd(paper, tmp_path / "other")   # a new calibration: the replicates
    assert fresh == {"bucket_aor_deg": 0.7, "anchor_aor_deg": 4.0} and source.startswith("replicates")
    pooled, source = calibrate.seed_sd(quick, tmp_path / "quick")  # the rigs' committed pooled sd first
    assert pooled == cfg["profiles"]["quick"]["sequential"]["seed_sd_deg"] and "pooled replicate sd" in source


def test_lhs_runs_pairs_the_angles_of_each_design_point(tmp_path):
    rows = [("p01", "bucket", 20.0), ("p01", "anchor", 30.0), ("p02", "bucket", 25.0), ("p02", "anchor", None),
            ("p03", "anchor", 33.0), ("p03", "bucket", 22.0), ("c1", "bucket", 21.0), ("c1", "anchor", 31.0)]
    factors = {"p01": 0.1, "p02": 0.2, "p03": 0.3, "c1": 0.325}
    pd.DataFrame([{"shape": 2, "point": p, "test": t, "aor_deg": a, **dict.fromkeys(FACTORS, factors[p])}
                  for p, t, a in rows]).to_csv(tmp_path / "runs.csv", index=False)
    X, Y = calibrate.lhs_runs(tmp_path, 2)
    assert X["cc_stat"].tolist() == [0.1, 0.3]                        # p02 lacks its anchor angle, c1 is a replicate
    assert Y == {"bucket_aor_deg": pytest.approx([20.0, 22.0]), "anchor_aor_deg": pytest.approx([30.0, 33.0])}
    assert calibrate.lhs_runs(tmp_path, 1) is None


def test_versus_lhs_counts_the_points_from_which_on_the_set_is_as_tight(monkeypatch):
    monkeypatch.setattr(sequential, "set_size", lambda *args: {"acceptance": 0.15})
    records = [{"points": n, "set": {"acceptance": a}} for n, a in ((8, 0.3), (9, 0.1), (10, 0.2), (11, 0.1), (12, 0.05))]
    lhs = (pd.DataFrame({f: [0.2] * 27 for f in FACTORS}), {})
    none = CalibrationProblem({}, {}, {}, 0)
    out = calibrate.versus_lhs(records, lhs, none)
    assert out["lhs_points"] == 27 and out["points_to_lhs_tightness"] == 11   # 9 was, 10 was not again
    assert calibrate.versus_lhs(records[:3], lhs, none)["points_to_lhs_tightness"] is None
    empty = records + [{"points": 13, "set": {"acceptance": 0.0}}]                # no calibration, not a tight one
    assert calibrate.versus_lhs(empty, lhs, none)["points_to_lhs_tightness"] is None
    assert calibrate.versus_lhs(records, None, none) is None


def test_set_check_runs_points_of_the_set_and_counts_the_lab_matches():
    problem = CalibrationProblem.of(config.load(), {"bucket_aor_deg": 1.5, "anchor_aor_deg": 2.5}).reseeded(3)
    targets = problem.targets

    def angles(points, shift=0.0):   # noise-free angles rising with friction, the lab inside the box
        x = points[list(FACTORS)].to_numpy()
        return {"bucket_aor_deg": 12 + 25 * x[:, 0] + 80 * x[:, 1] + 15 * x[:, 2] + shift,
                "anchor_aor_deg": 14 + 30 * x[:, 0] + 120 * x[:, 1] + 2 * x[:, 2] + shift}

    records = sequential.run_rounds(angles, problem, 8, 2, 12)
    right = calibrate.set_check(records, problem, 5, angles)
    assert right["checked"] == 5 and right["matched"] >= 4      # the rigs the GPs learned: the set's points match
    runs = pd.concat([r["new"] for r in records], ignore_index=True)
    kept = sequential.set_points(runs[list(FACTORS)], {r: runs[r].to_numpy() for r in targets},
                                 problem.reseeded(sequential.round_seed(3, records[-1]["round"])))
    assert len(kept) > 5 and pd.DataFrame(right["points"])[list(FACTORS)].to_numpy() == pytest.approx(
        kept[list(FACTORS)].head(5).to_numpy(), abs=1e-6)           # the first points of the set the rounds report
    biased = calibrate.set_check(records, problem, 5, lambda pts: angles(pts, shift=12.0))
    assert biased["checked"] == 5 and biased["matched"] == 0    # 12 deg off: beyond every band
    far = [{**r, "new": r["new"].assign(**{k: r["new"][k] + 40.0 for k in targets})} for r in records]

    def never(points):
        raise AssertionError("an empty set runs nothing")
    assert calibrate.set_check(far, problem, 5, never) == {"checked": 0, "matched": 0, "points": []}
