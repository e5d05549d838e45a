"""A finished smoke study without YADE, for tests of collect, analyze and report: the tables of
`./study design`, each run's params.json as `./study run` writes it (runs.folder.prepare) and a
result.json of its rig's schema whose angles rise with the friction factors (plus seed noise,
`noise_deg`; 0: replicates agree exactly). Bucket runs also get the profile.csv of that angle."""
import json
import math
from pathlib import Path

import numpy as np

from core import config, names
from core.names import FACTORS
from doe import design
from runs import folder, runners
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


def make(config_path, results, noise_deg=1.0):
    """Design the smoke profile of config_path under results/smoke and finish every run; returns
    (env for ./study, results/smoke)."""
    env = {"STUDY_CONFIG": str(config_path), "STUDY_RESULTS": str(results)}
    cfg = config.load(config_path)
    root = Path(results) / "smoke"
    design.write(cfg, "smoke", root)
    for job in runners.load_jobs(root):
        finish(cfg, job, noise_deg)
    return env, root
