"""Gather finished runs into runs.csv (one row per run, shared fills apart), checked against their table rows."""
import pandas as pd

from core import names
from core.jsonio import read_json
from core.names import FACTORS
from runs.runners import is_done, state

BOOKKEEPING = ("run_token",)     # result.json values that are not results


def point_of(name):
    """The design point of run `name` <test>_s<shape>_<point>: p07, c1 (a replicate), r01_00 (round 1 of
    ./study calibrate), check_r03_00 (its set check)."""
    return name.split("_", 2)[2]


def collect(cfg, jobs, top):
    """(DataFrame of finished runs, [names of runs missing or not matching their row]).

    A row holds the run id, test, shape, design point, the four factors, every
    scalar of result.json (per-position anchor angles as aor_pos1..4), the
    CPU hours of the run and its folder relative to the results folder `top` (run_dir).
    """
    rows, missing = [], []
    for j in jobs:
        if j.is_fill:
            continue
        if not is_done(j, cfg):
            missing.append(f"{j.name} ({state(j, cfg)})")
            continue
        res = read_json(j.run_dir / names.RESULT)
        row = {"run_id": j.name, "test": j.test, "shape": int(j.row["shape"]),
               "point": point_of(j.name), "seed": int(j.row["seed"]), **{f: j.row[f] for f in FACTORS},
               "run_dir": j.run_dir.relative_to(top).as_posix()}
        for k, v in res.items():
            if isinstance(v, (int, float, str, bool)) and k not in BOOKKEEPING:
                row[k] = v
        for k, a in enumerate(res.get("aor_positions_deg", []), 1):
            row[f"aor_pos{k}"] = a
        row["cpu_h"] = res["cpu_s"] / 3600.0
        rows.append(row)
    return pd.DataFrame(rows), missing


def fill_cpu_hours(cfg, jobs):
    """{(test, shape): CPU hours} of the finished shared fills."""
    return {(j.test, int(j.row["shape"])): read_json(j.run_dir / names.RESULT)["cpu_s"] / 3600.0
            for j in jobs if j.is_fill and is_done(j, cfg)}


def cost_table(runs, fills=None):
    """CPU hours per simulation by test and shape (the paper's 'h per simulation'), the shared
    fill's CPU hours (`fills`: {(test, shape): h}, 0 without one) and the total of both."""
    cols = ["test", "shape", "runs", "cpu_h_mean", "fill_cpu_h", "cpu_h_total"]
    if runs.empty:
        return pd.DataFrame(columns=cols)
    g = runs.groupby(["test", "shape"])["cpu_h"]
    out = pd.DataFrame({"runs": g.size(), "cpu_h_mean": g.mean(), "cpu_h_total": g.sum()}).reset_index()
    out["fill_cpu_h"] = [(fills or {}).get((t, int(s)), 0.0) for t, s in zip(out.test, out["shape"])]
    out["cpu_h_total"] += out.fill_cpu_h
    return out[cols]
