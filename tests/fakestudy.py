"""A finished smoke study without YADE, for tests of collect, analyze and report: a config copy whose
smoke profile is a Latin hypercube (or calibrates sequentially: make_calibration), the tables of
`./study design` (or of a calibration), each run's params.json as `./study run` writes it (runs.folder.prepare) and a
result.json of its rig's schema whose angles rise with the friction factors (plus seed noise,
`noise_deg`; 0: replicates agree exactly). Bucket runs also get the profile.csv of that angle."""
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from conftest import ROOT
from core import config, names
from core.jsonio import write_json
from core.layout import Paths
from core.names import FACTORS, TESTS
from core.study import Study
from doe import calibrate, design
from runs import folder, runners
from runs.tables import write_table
from test_result_schema import GOOD, RUN


def angle(row, noise_deg):
    """Made-up angle of repose [deg] of a table row: 15..45 deg over the bounds, seed noise noise_deg."""
    base = 15.0 + 30.0 * np.mean([row[f] / (0.55 if f.endswith("stat") else 0.1) for f in FACTORS])
    return float(base + noise_deg * math.sin(row["seed"]))


def bucket_result(cfg, row, noise_deg):
    """(result dict, profile.csv text) of a bucket run: a straight flank at angle() from the back wall."""
    length = config.rig_values(cfg, "bucket", "smoke")["length_mm"]
    x = np.arange(2.5, length, 5.0)
    h = np.clip(40.0 - np.tan(np.radians(angle(row, noise_deg))) * x, 0.0, None)
    res = {**GOOD["bucket"], "aor_deg": angle(row, noise_deg), "profile_x_mm": x.tolist(),
           "profile_h_mm": h.tolist(), "profile_lab_mm": h.tolist(), "mse_mm2": 1.0}
    text = "x_mm,h_sim_mm,h_lab_mm\n" + "".join(f"{a:.3f},{b:.3f},{b:.3f}\n" for a, b in zip(x, h))
    return res, text


def anchor_result(row, noise_deg):
    a = angle(row, noise_deg)
    return {**GOOD["anchor"], "aor_deg": a, "aor_positions_deg": [a - 0.5, a + 0.5, a - 0.2, a + 0.2]}


def finish(cfg, job, noise_deg=1.0):
    """Write job's params.json (fresh token) and a result.json that counts."""
    token = folder.prepare(job.run_dir, job.doc(cfg))
    row = {**job.row, **job.doc(cfg)["params"]}
    if job.is_fill:
        res = dict(GOOD["fill"])
    elif job.test == "bucket":
        res, text = bucket_result(cfg, row, noise_deg)
        (job.run_dir / names.PROFILE_CSV).write_text(text)
    else:
        res = anchor_result(row, noise_deg)
    res = {**res, **RUN, "shape": int(row["shape"]), "run_token": token}
    (job.run_dir / names.RESULT).write_text(json.dumps(res))


def config_copy(folder, calibration="lhs"):
    """config/ copied into `folder` with the smoke profile's [profiles.smoke] calibration set; the TOML path."""
    shutil.copytree(ROOT / "config", Path(folder) / "config")
    path = Path(folder) / "config" / "study.toml"
    text = path.read_text()
    assert 'calibration = "sequential"' in text
    path.write_text(text.replace('calibration = "sequential"', f'calibration = "{calibration}"', 1))
    return path


def finish_all(cfg, root, noise_deg):
    for job in runners.load_jobs(root):
        finish(cfg, job, noise_deg)


def make(folder, noise_deg=1.0):
    """A Latin hypercube smoke study under folder/results/smoke (config in folder/config): designed, every
    run finished; returns (env for ./study, results/smoke)."""
    path = config_copy(folder)
    cfg, root = config.load(path), Path(folder) / "results" / "smoke"
    design.write(Study(cfg, "smoke", Paths(root)))
    finish_all(cfg, root, noise_deg)
    return {"STUDY_CONFIG": str(path), "STUDY_RESULTS": str(root.parent)}, root


def make_calibration(folder, points=(3, 2), checked=2):
    """A sequential smoke study whose ./study calibrate ran rounds of `points` points and a set check of
    `checked` (tables under calibrate/batch, rounds.csv, calibrate.json; runs finished); (env, results/smoke)."""
    path = config_copy(folder, "sequential")
    cfg, top = config.load(path), Path(folder) / "results" / "smoke"
    shape, rng = cfg["profiles"]["smoke"]["sequential"]["shape"], np.random.default_rng(3)
    tags = [(f"r{r:02d}", n) for r, n in enumerate(points)] + [(calibrate.check_tag(len(points) - 1), checked)]
    for tag, n in tags:
        for test in TESTS:
            rows = [design.run_row(calibrate.run_name(test, shape, tag, i), shape, "smoke", cfg["doe"]["seed"],
                                   dict(zip(FACTORS, rng.uniform(0.1, 0.5, 4).round(6)))) for i in range(n)]
            write_table(top / "calibrate" / "batch" / f"{test}_s{shape}_{tag}.table", rows)
    pd.DataFrame({"round": range(len(points)), "points": np.cumsum(points)}).to_csv(top / "calibrate" / "rounds.csv",
                                                                                    index=False)
    write_json(top / "calibrate" / "calibrate.json", {"shape": shape, "round": len(points) - 1,
                                                      "set_check": {"checked": checked}})
    finish_all(cfg, top / "calibrate", 1.0)
    return {"STUDY_CONFIG": str(path), "STUDY_RESULTS": str(top.parent)}, top
