"""./run_all.sh --profile smoke end to end, both chains: the default sequential one (calibrate rounds, the set
check at fresh seeds, validation at a point of the checked set, report) and the paper's Latin hypercube
(smoke with calibration = "lhs"): a complete report whose numbers come from the runs."""
import json
import os
import re
import subprocess

import pandas as pd
import pytest

from conftest import ROOT
from core import config
from postproc.rig_check import reference_runs


def run_all(env, timeout=3000):
    return subprocess.run([str(ROOT / "run_all.sh"), "--profile", "smoke"], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_run_all_smoke_calibrates_sequentially_and_checks_its_set(tmp_path, config_copy):
    kept = tmp_path / "kept"                                 # keep_runs: the runs kept as they finish (doe.keeper)
    path = config_copy(("check = 2, seed_sd_deg", f'check = 2, keep_runs = "{kept}", seed_sd_deg'))
    env = dict(os.environ, STUDY_RESULTS=str(tmp_path / "first"), STUDY_CONFIG=str(path))
    p = run_all(env)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    root = tmp_path / "first" / "smoke"
    assert "== design" not in p.stdout and "== calibrate" in p.stdout          # the sequential chain
    assert "[study] " in p.stdout and "at the budget" in p.stdout               # one line across the whole run
    summary = json.loads((root / "report" / "summary.json").read_text())
    cal = json.loads((root / "calibrate" / "calibrate.json").read_text())
    html = (root / "report" / "index.html").read_text()
    check = summary["sequential"]["set_check"]
    assert check["checked"] == cal["set_check"]["checked"] and check["matched"] == cal["set_check"]["matched"]
    runs = pd.read_csv(root / "runs.csv")                                        # the rounds' and the check's runs
    assert len(runs) == 2 * (cal["points"] + check["checked"]) and runs["run_dir"].str.startswith("calibrate/runs/").all()
    if check["checked"]:                                                         # a set: its lo/hi, its check
        assert set(summary["calibrated_set"]) == set(cal["set"]["lo"])
        for f, c in summary["calibrated_set"].items():
            assert c["lo"] == cal["set"]["lo"][f] and c["hi"] == cal["set"]["hi"][f]
        lo, hi = check["interval_95"]
        assert 0.0 <= lo <= check["matched"] / check["checked"] <= hi <= 1.0
        assert f"{check['matched']} of {check['checked']} points drawn from the calibrated set" in html
        point = summary["validation_point"]
        assert point["point"] in [{f: q[f] for f in point["point"]} for q in cal["set_check"]["points"]]
        verify = json.loads((root / "validation" / "validation.json").read_text())["verification"]
        assert verify["bucket"]["run_dir"].startswith("calibrate/runs/bucket_s2_check_r")   # its set-check runs
    else:                                                                        # empty: the nearest point, said so
        assert summary["calibrated_set"] == {} and "EMPTY" in html
        assert summary["validation_point"]["point"] == {f: float(v) for f, v in cal["best"].items()}
    auger = json.loads((root / "validation" / "auger_450" / "result.json").read_text())
    assert summary["validation"]["mass_flow_kg_s"]["450"] == auger["mass_flow_kg_s"]
    own = ["auger_250", "auger_450"] + ([] if check["checked"] else ["verify_bucket", "verify_anchor"])  # not in runs.csv
    cpu = runs["cpu_h"].sum() * 3600 + sum(json.loads((root / "validation" / d / "result.json").read_text())["cpu_s"]
                                           for d in own)
    assert abs(summary["cost"]["cpu_s"] - cpu) < 1e-6 * cpu and summary["cost"]["wall_s"] > 0
    assert summary["paper_method"]["in_calibrated_set"] in (True, False)         # the paper's method, beside
    assert "Cost of this run" in html and "method on the same runs" in html
    made = {d.name for d in (root / "calibrate" / "runs").iterdir()} | set(own)
    assert {d.name for d in kept.glob("smoke_s2/*") if d.is_dir()} == made                    # every run kept
    for d in kept.glob("smoke_s2/*_s2_*"):
        assert {"params.json", "result.json", "material.json", "command.txt", "particles.npz"} <= {f.name for f in d.iterdir()}
    new = dict(env, STUDY_RESULTS=str(tmp_path / "new"))     # a new machine: results/ gone, the kept runs there
    again = run_all(new, timeout=900)
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    assert not re.search(r"[1-9]\d* to run", again.stdout) and "runs copied from the committed runs" in again.stdout
    resumed = json.loads((tmp_path / "new" / "smoke" / "report" / "summary.json").read_text())
    assert resumed["calibrated_set"] == summary["calibrated_set"] and resumed["cost"]["cpu_s"] == summary["cost"]["cpu_s"]
    assert resumed["cost"]["wall_s"] > summary["cost"]["wall_s"]              # both invocations, from the kept wall.log


def test_run_all_smoke_lhs_chain_produces_a_complete_report(tmp_path, config_copy):
    path = config_copy(('calibration = "sequential"      # ./run_all.sh', 'calibration = "lhs"      # ./run_all.sh'))
    env = dict(os.environ, STUDY_RESULTS=str(tmp_path), STUDY_CONFIG=str(path))
    p = run_all(env)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    root = tmp_path / "smoke"
    summary = json.loads((root / "report" / "summary.json").read_text())
    html = (root / "report" / "index.html").read_text()
    for key in ("optimum", "best_shape", "metamodels", "verification", "validation", "profile",
                "noise", "surrogates", "calibrated_set", "sobol", "scale_bridge"):
        assert key in summary
    bridge = summary["scale_bridge"]      # the best shape's, or the shape of the reference runs when it lost
    seeds = {}
    for r in reference_runs(config.load(path), bridge["shape"]):                             # reference/: the mean of each point's seeds
        seeds.setdefault((r["rig"], r["point"]), []).append(r["aor_deg"])
    refs = {k: sum(v) / len(v) for k, v in seeds.items()}
    assert refs and {(b["rig"], b["point"]): b["paper_deg"] for b in bridge["runs"]} == pytest.approx(refs)
    assert "Scale bridge from the design" in html
    calibration = json.loads((root / "analysis" / "calibration.json").read_text())
    for response in ("bucket_aor_deg", "anchor_aor_deg", "bucket_mse_mm2", "anchor_mse_deg2"):
        assert summary["noise"][response]["n"] == 3 and summary["noise"][response]["sd"] > 0   # the replicates
        assert summary["surrogates"][response]["family"] in ("stepwise", "quadratic", "gp")
        assert summary["surrogates"][response]["discrepancy_sd"] >= 0.0              # the CV check of its sd
        assert set(summary["sobol"][response]) == {"cc_stat", "cc_roll", "ca_stat", "ca_roll"}
    assert summary["calibrated_set"] == {f: {k: c[k] for k in ("lo", "hi", "verdict")}
                                         for f, c in calibration["calibrated_set"].items()}
    seeds = [json.loads((root / "validation" / name / "result.json").read_text())["aor_deg"]
             for name in ("verify_bucket", "verify_bucket_seed20190102", "verify_bucket_seed20190103")]
    assert summary["verification"]["bucket_n"] == 3
    assert abs(summary["verification"]["bucket_mean_deg"] - sum(seeds) / 3) < 1e-9
    assert summary["profile"] == "smoke" and "smoke" in html
    optimum = json.loads((root / "analysis" / "optimum.json").read_text())
    assert summary["best_shape"] == optimum["best_shape"]
    assert summary["optimum"] == optimum["optimum"]
    models = json.loads((root / "analysis" / "metamodels.json").read_text())[str(optimum["best_shape"])]
    for test in ("bucket", "anchor"):
        assert summary["metamodels"][test]["r2"] == models[test]["r2"]
        assert summary["metamodels"][test]["terms"] == models[test]["terms"]
    verify = json.loads((root / "validation" / "verify_bucket" / "result.json").read_text())
    assert summary["verification"]["bucket_aor_deg"] == verify["aor_deg"]
    auger = json.loads((root / "validation" / "auger_450" / "result.json").read_text())
    assert summary["validation"]["mass_flow_kg_s"]["450"] == auger["mass_flow_kg_s"]
    runs = pd.read_csv(root / "runs.csv")
    assert len(runs) == 24 and runs["aor_deg"].notna().all()          # 2 tests x 2 shapes x (3 points + 3 replicates)
    again = run_all(env, timeout=600)
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    assert "24 already done, 0 to run" in again.stdout
    assert "[validate] 8 runs, 8 done already, 0 to run" in again.stdout        # 3 + 3 verification seeds, 2 augers
    validation = json.loads((root / "validation" / "validation.json").read_text())
    piles = validation["auger"]["450"]["piles"]                                  # how each pile was measured
    assert {m: p["n_kernels"] for m, p in piles.items()} == {m: p["n_kernels"] for m, p in auger["piles"].items()}
    assert {p["measured"] for p in piles.values()} == {"as poured"}              # smoke: keep_pile = "yes"
    assert not list((root / "validation").glob("liggghts_*"))                    # the twins are ./study crosscheck's
