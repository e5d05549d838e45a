"""Gather finished runs into runs.csv (one row per run), checked against their table rows."""
import pandas as pd

from doe.design import FACTORS
from doe.runners import is_done, wanted
from studylib import runio


def state(job, cfg):
    """Why a run does not count: 'not run', 'stale' (another row or physics config) or 'failed'."""
    if not (job.run_dir / "params.json").exists():
        return "not run"
    if runio.same_params(job.run_dir, *wanted(job, cfg)):
        return "failed"
    return "stale: params.json differs from its table row or physics config"


def collect(cfg, jobs):
    """(DataFrame of finished runs, [names of runs missing or not matching their row]).

    A row holds the run id, test, shape, design point, the four factors, every
    scalar of result.json (per-position anchor angles as aor_pos1..4) and the
    CPU hours of the run.
    """
    rows, missing = [], []
    for j in jobs:
        if not is_done(j, cfg):
            missing.append(f"{j.name} ({state(j, cfg)})")
            continue
        res = runio.read_json(j.run_dir / "result.json")
        row = {"run_id": j.name, "test": j.test, "shape": int(j.row["shape"]),
               "point": j.name.rsplit("_", 1)[-1], **{f: j.row[f] for f in FACTORS}}
        for k, v in res.items():
            if isinstance(v, (int, float, str, bool)):
                row[k] = v
        for k, a in enumerate(res.get("aor_positions_deg", []), 1):
            row[f"aor_pos{k}"] = a
        row["cpu_h"] = res["cpu_s"] / 3600.0
        rows.append(row)
    return pd.DataFrame(rows), missing


def cost_table(runs):
    """CPU hours per simulation by test and shape (the paper's 'h per simulation')."""
    if runs.empty:
        return pd.DataFrame(columns=["test", "shape", "runs", "cpu_h_mean", "cpu_h_total"])
    g = runs.groupby(["test", "shape"])["cpu_h"]
    return pd.DataFrame({"runs": g.size(), "cpu_h_mean": g.mean(), "cpu_h_total": g.sum()}).reset_index()
