"""Gather finished runs into runs.csv (one row per run, shared fills apart), checked against their table rows."""
import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import pandas as pd

from core import atomic, layout, names
from core.config import Config
from core.jsonio import read_json, write_json
from core.names import FACTORS
from core.result_schema import N_SIDES, measured_sides
from core.schema import ConfigError
from core.study import Study
from doe import calibrate, design
from runs.runners import Job, check_rows, is_done, state

BOOKKEEPING = ("run_token",)     # result.json values that are not results
IDENTITY = ("run_id", "test", "shape", "point", "seed", *FACTORS, "run_dir")   # columns the table gives, not the run


def identity_problem(row: Mapping[str, Any], res: Mapping[str, Any]) -> str | None:
    """Why a result.json that names an identity or factor column with another value than its table row
    cannot count ('<key> = <value>: ...'), else None."""
    for key in IDENTITY:
        if key in res and res[key] != row[key]:
            return f"{key} = {res[key]!r}: must equal {row[key]!r}, the value of its table row"
    return None


def anchor_sides(res: Mapping[str, Any]) -> dict[str, Any]:
    """runs.csv columns of an anchor result: aor_pos1..4 (NaN for a side that fell back to the default
    angle, core.result_schema.measured_sides), aor_sides_measured and aor_deg, the mean of the measured
    sides (the result's own aor_deg when all 4 are)."""
    sides = dict(measured_sides(res))
    out = {f"aor_pos{k}": sides.get(k, math.nan) for k in range(1, len(res["aor_positions_deg"]) + 1)}
    full = len(sides) == len(res["aor_positions_deg"])
    return {**out, "aor_sides_measured": len(sides),
            "aor_deg": res["aor_deg"] if full else sum(sides.values()) / len(sides)}


def check_study(study: Study, jobs: Sequence[Any]) -> None:
    """The tables of `jobs` (study.tables_dir) are the profile's whole study: the calibration's
    (doe.calibrate.check_tables) where ./study calibrate wrote them, else design.csv's
    (doe.design.check_study); ConfigError naming the first missing table or bad row."""
    root = study.tables_dir
    if not jobs and study.calibrates_sequentially:
        raise ConfigError("--profile", study.profile, f"a profile with tables in {root / layout.BATCH}: "
                          "run ./study calibrate first (or ./study design for its Latin hypercube)")
    if root == study.paths.root:                       # the design's tables (any profile may run them)
        return design.check_study(study, jobs)
    check_rows(study.config, jobs)
    calibrate.check_tables(root, jobs)


def point_of(name: str) -> str:
    """The design point of run `name` <test>_s<shape>_<point>: p07, c1 (a replicate), r01_00 (round 1 of
    ./study calibrate), check_r03_00 (its set check)."""
    return name.split("_", 2)[2]


def collect(cfg: Config, jobs: Iterable[Job], top: str | Path) -> tuple[pd.DataFrame, list[str]]:
    """(DataFrame of finished runs, [names of runs missing or not matching their row]).

    A row holds the run id, test, shape, design point, the four factors, every
    scalar of result.json (anchor: anchor_sides: aor_pos1..4, aor_sides_measured), the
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
        why = identity_problem(row, res)
        if why:
            missing.append(f"{j.name} (failed: {j.run_dir / names.RESULT}: {why})")
            continue
        for k, v in res.items():
            if isinstance(v, (int, float, str, bool)) and k not in BOOKKEEPING:
                row[k] = v
        if j.test == "anchor":
            row.update(anchor_sides(res))
        row["cpu_h"] = res["cpu_s"] / 3600.0
        rows.append(row)
    return pd.DataFrame(rows), missing


def fallbacks(runs: pd.DataFrame) -> list[str]:
    """run_ids of the anchor runs with a side that fell back to the default angle (not counted)."""
    if "aor_sides_measured" not in runs:
        return []
    return list(runs.loc[runs.aor_sides_measured.notna() & (runs.aor_sides_measured < N_SIDES), "run_id"])


def write(root: Path, runs: pd.DataFrame, costs: pd.DataFrame) -> None:
    """runs.csv and cost.csv under `root`, each complete or not replaced (core.atomic); layout.COST_RECORD
    first, so a crash between the files leaves a record that does not match (./study report refuses)."""
    text = runs.to_csv(index=False)
    write_json(root / layout.COST_RECORD, {layout.RUNS_CSV: atomic.text_sha256(text)})
    atomic.write_csv(root / layout.COST_CSV, costs)
    atomic.write_text(root / layout.RUNS_CSV, text)


def fill_cpu_hours(cfg: Config, jobs: Iterable[Job]) -> dict[tuple[str, int], float]:
    """{(test, shape): CPU hours} of the finished shared fills."""
    return {(j.test, int(j.row["shape"])): read_json(j.run_dir / names.RESULT)["cpu_s"] / 3600.0
            for j in jobs if j.is_fill and is_done(j, cfg)}


def cost_table(runs: pd.DataFrame, fills: Mapping[tuple[str, int], float] | None = None) -> pd.DataFrame:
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
