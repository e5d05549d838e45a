"""./run_all.sh --profile smoke end to end: a complete report whose numbers come from the runs."""
import json
import os
import shutil
import subprocess

import pandas as pd

from conftest import ROOT
from postproc.rig_check import reference_runs


def test_run_all_smoke_produces_a_complete_report(tmp_path):
    env = dict(os.environ, STUDY_RESULTS=str(tmp_path))
    p = subprocess.run([str(ROOT / "run_all.sh"), "--profile", "smoke"], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=3000)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    root = tmp_path / "smoke"
    summary = json.loads((root / "report" / "summary.json").read_text())
    html = (root / "report" / "index.html").read_text()
    for key in ("optimum", "best_shape", "metamodels", "verification", "validation", "profile",
                "noise", "surrogates", "calibrated_set", "sobol", "scale_bridge"):
        assert key in summary
    bridge = summary["scale_bridge"]      # the best shape's, or the shape of the reference runs when it lost
    refs = {(r["rig"], r["point"]): r["aor_deg"] for r in reference_runs(bridge["shape"])}
    assert refs and {(b["rig"], b["point"]): b["paper_deg"] for b in bridge["runs"]} == refs   # reference/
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
    again = subprocess.run([str(ROOT / "run_all.sh"), "--profile", "smoke"], cwd=ROOT, env=env,
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    assert "24 already done, 0 to run" in again.stdout
    assert "[validate] 8 runs, 8 done already, 0 to run" in again.stdout        # 3 + 3 verification seeds, 2 augers
    validation = json.loads((root / "validation" / "validation.json").read_text())
    piles = validation["auger"]["450"]["piles"]                                  # how each pile was measured
    assert {m: p["n_kernels"] for m, p in piles.items()} == {m: p["n_kernels"] for m, p in auger["piles"].items()}
    assert {p["measured"] for p in piles.values()} == {"as poured"}              # smoke: keep_pile = "yes"
    twin = root / "validation" / "liggghts_450" / "result.json"
    if shutil.which("liggghts"):                                                 # the code-to-code twin, reused
        assert validation["auger"]["450"]["liggghts"]["mass_flow_kg_s"] == json.loads(twin.read_text())["mass_flow_kg_s"]
    else:
        assert validation["auger"]["450"]["liggghts"] is None and not twin.exists()
