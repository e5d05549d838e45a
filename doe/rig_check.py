"""`./study rig-check`: do a profile's calibration rigs respond to friction as the paper's rigs do?

Each rig (bucket, anchor) runs at the low corner of [doe].bounds, at Table 2 (the [pairs]
friction of the config) and at the high corner, with several seeds each (batch/<rig>_s<shape>.table
under results/<profile>/rig_check/). postproc.rig_check turns the angles into the verdicts
(monotone, not_saturated, tracks_paper, pass) against the paper-scale reference runs kept in
reference/ (postproc.rig_check.reference_runs), where they exist.
"""
from typing import Iterable

import pandas as pd

from core import layout, names
from core.config import Config
from core.jsonio import read_json
from core.names import FACTORS, TESTS
from core.study import Study
from doe.design import clear_tables, corners, run_row
from runs.runners import Job, is_done
from runs.tables import write_table

DIAGNOSTICS = {"bucket": {"plateau_cells": "aor_plateau_cells", "flank_len_kernels": "flank_len_kernels",
                          "flank_too_short": "flank_too_short"},
               "anchor": {"apex_height_mm": "apex_height_mm", "available_mm": "available_mm",
                          "flank_len_kernels": "flank_len_kernels", "saturated": "saturated"}}   # column: result key


def points(cfg: Config) -> dict[str, dict[str, float]]:
    """{point: {factor: value}}: the low corner, Table 2 (the config's [pairs]) and the high corner."""
    pairs, corner = cfg["pairs"], corners(cfg)
    table2 = {"cc_stat": pairs["corn-corn"]["static"], "cc_roll": pairs["corn-corn"]["rolling"],
              "ca_stat": pairs["corn-acrylic"]["static"], "ca_roll": pairs["corn-acrylic"]["rolling"]}
    return {"low": corner["low"], "table2": {f: float(table2[f]) for f in FACTORS}, "high": corner["high"]}


def write(study: Study, shape: int, seeds: Iterable[int], density: float | None = None) -> None:
    """One table per rig under rig_check/batch: every point x seed; density [kg/m3] when not the config's."""
    root = study.paths.rig_check
    clear_tables(root)
    for rig in TESTS:
        rows = [run_row(f"{rig}_s{shape}_{point}_seed{seed}", shape, study.profile, seed, values, density)
                for point, values in points(study.config).items() for seed in seeds]
        write_table(root / layout.BATCH / f"{rig}_s{shape}.table", rows)


def angles(cfg: Config, jobs: Iterable[Job]) -> pd.DataFrame:
    """One row per finished run: rig, point, seed, aor_deg and the rig's diagnostics (DIAGNOSTICS)."""
    rows = []
    for j in jobs:
        if not is_done(j, cfg):
            continue
        _, _, point, seed = j.name.split("_")
        res = read_json(j.run_dir / names.RESULT)
        rows.append({"rig": j.test, "point": point, "seed": int(seed[4:]), "aor_deg": res["aor_deg"],
                     **{col: res[key] for col, key in DIAGNOSTICS[j.test].items()}})
    return pd.DataFrame(rows)
