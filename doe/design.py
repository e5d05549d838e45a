"""Seeded Latin hypercube over the four friction parameters and the yade-batch
tables of a profile (§DEM material properties initialization: 27 points,
the same for every shape and both tests).
"""
import shutil
from pathlib import Path
from typing import Any, Mapping, Sequence

import pandas as pd
from scipy.stats import qmc

from core import atomic, config, layout, names
from core.config import Config
from core.names import FACTORS, TESTS
from core.schema import ConfigError
from core.study import Study
from doe.density import profile_density
from runs import runners
from runs.tables import write_table

DECIMALS = 6


def sample(bounds: Mapping[str, Sequence[float]], n: int, seed: int) -> pd.DataFrame:
    """n x 4 Latin hypercube (scipy.stats.qmc, seeded) scaled to bounds {factor: (lo, hi)}.

    Values are rounded to 6 decimals so the design and the tables hold the same numbers.
    """
    unit = qmc.LatinHypercube(d=len(FACTORS), seed=seed).random(n)
    lo = [bounds[f][0] for f in FACTORS]
    hi = [bounds[f][1] for f in FACTORS]
    pts = qmc.scale(unit, lo, hi).round(DECIMALS)
    df = pd.DataFrame(pts, columns=FACTORS)
    df.insert(0, "point", [f"p{i + 1:02d}" for i in range(n)])
    return df


def run_id(test: str, shape: int, point: str) -> str:
    """Name of one run, e.g. bucket_s2_p07."""
    return f"{test}_s{shape}_{point}"


def density_column(density: float | None) -> dict[str, float]:
    """Table column of a particle density [kg/m3] that is not the config's (None: no column)."""
    return {} if density is None else {"density_kg_m3": float(density)}


def check_study(study: Study, jobs: Sequence[runners.Job]) -> None:
    """The tables of `jobs` (runs.runners.load_jobs) are the whole study of design.csv and the config:
    ConfigError naming the first missing table, bad value or row that differs (nothing is run)."""
    if not jobs:
        raise ConfigError("--profile", study.profile, f"a profile with tables in {study.paths.batch}: "
                          "run ./study design first")
    runners.check_rows(study.config, jobs)             # values in range first, then the match with design.csv
    check_tables(study, jobs)


def clear_tables(root: str | Path) -> None:
    """Remove the tables under root/batch and root/batch/fills (a shape dropped from a profile must not run)."""
    batch = Path(root) / layout.BATCH
    for old in [*batch.glob("*_s*.table"), *(batch / layout.FILLS).glob("*_s*.table")]:
        old.unlink()


def fill_row(test: str, shape: int, profile: str, seed: int, density: float | None = None) -> dict[str, Any]:
    """yade-batch row of the fill shared by a (test, shape) table: made with the config's pair friction."""
    return {"description": f"{test}_s{shape}_fill", "shape": int(shape), "profile": profile, "seed": int(seed),
            **density_column(density), "save_fill": 1, "out": f"fills/{test}_s{shape}_fill"}


def run_row(rid: str, shape: int, profile: str, seed: int, factors: Mapping[str, Any], density: float | None = None,
            fill: str | None = None) -> dict[str, Any]:
    """yade-batch row of run `rid` at `factors` {factor: value}; density [kg/m3] when not the config's;
    fill: the fill.npz it starts from (relative to the results folder), None = it pours its own."""
    return {"description": rid, "shape": int(shape), "profile": profile, "seed": int(seed),
            **{f: float(factors[f]) for f in FACTORS}, **density_column(density),
            **({"fill_file": fill} if fill else {}), "out": f"{layout.RUNS}/{rid}"}


def corners(cfg: Config) -> dict[str, dict[str, float]]:
    """{corner: {factor: value}} of the design bounds: all four factors low, then all high."""
    b = cfg["doe"]["bounds"]
    return {"low": {f: float(b[f][0]) for f in FACTORS}, "high": {f: float(b[f][1]) for f in FACTORS}}


def centre(bounds: Mapping[str, Sequence[float]]) -> dict[str, float]:
    """{factor: centre of its bounds}, rounded like the design."""
    return {f: round(0.5 * (bounds[f][0] + bounds[f][1]), DECIMALS) for f in FACTORS}


def replicate_rows(cfg: Config, test: str, shape: int, profile: str,
                   density: float | None = None) -> list[dict[str, Any]]:
    """Rows of the [doe] replicates at the design centre: point c<k>, seed = doe.seed + k, each pouring
    its own fill (the seed-to-seed noise includes the fill's)."""
    seed, mid = cfg["doe"]["seed"], centre(cfg["doe"]["bounds"])
    return [run_row(run_id(test, shape, f"c{k}"), shape, profile, seed + k, mid, density)
            for k in range(1, config.replicates(cfg, profile) + 1)]


def table_rows(design: pd.DataFrame, test: str, shape: int, profile: str, seed: int, density: float | None = None,
               fill: str | None = None) -> list[dict[str, Any]]:
    """yade-batch rows of one (test, shape) table, one per design point (run_row)."""
    return [run_row(run_id(test, shape, rec["point"]), shape, profile, seed, rec, density, fill)
            for rec in design.to_dict("records")]


def tables(study: Study) -> tuple[pd.DataFrame, dict[Path, list[dict[str, Any]]]]:
    """(design, {table path: rows}) of the study's profile: per (test, shape) the Latin hypercube points in
    batch/<test>_s<shape>.table, the replicates at the centre in batch/<test>_s<shape>_replicates.table
    and, with doe.fill = "shared", the fill the design points start from in
    batch/fills/<test>_s<shape>.table (listed first)."""
    cfg, profile, batch = study.config, study.profile, study.paths.batch
    prof = cfg["profiles"][profile]
    design = sample(cfg["doe"]["bounds"], prof["doe_points"], cfg["doe"]["seed"])
    density = {shape: profile_density(study, shape) for shape in prof["shapes"]}
    out, seed, shared = {}, cfg["doe"]["seed"], cfg["doe"]["fill"] == "shared"
    for test in TESTS:
        for shape in prof["shapes"]:
            fill = None
            if shared:
                row = fill_row(test, shape, profile, seed, density[shape])
                out[batch / layout.FILLS / f"{test}_s{shape}.table"] = [row]
                fill = f"{row['out']}/{names.FILL_NPZ}"
            out[batch / f"{test}_s{shape}.table"] = table_rows(design, test, shape, profile, seed, density[shape], fill)
            if config.replicates(cfg, profile):
                out[batch / f"{test}_s{shape}_replicates.table"] = replicate_rows(cfg, test, shape, profile,
                                                                                  density[shape])
    return design, out


def write(study: Study) -> tuple[pd.DataFrame, dict[Path, list[dict[str, Any]]]]:
    """design.csv and the tables of `tables` in the study's results folder, all or nothing: the tables
    are written into a folder aside and swapped in for batch/ whole (core.atomic.swap_dir), then
    design.csv; an interrupted design leaves the old tables or the new (run and collect refuse a
    design.csv that does not match them). Returns (design, {table path: rows})."""
    design, rows = tables(study)                       # a bad density or config fails before anything is written
    batch = atomic.restore(study.paths.batch)
    new = atomic.aside(batch)
    try:
        for path, table in rows.items():
            write_table(new / path.relative_to(batch), table)
        atomic.swap_dir(new, batch)
    finally:
        shutil.rmtree(new, ignore_errors=True)
    atomic.write_csv(study.paths.design_csv, design)
    return design, {p: r for p, r in rows.items() if p.parent.name == layout.BATCH}


def check_tables(study: Study, jobs: Sequence[runners.Job]) -> None:
    """Every table row of `jobs` is the row ./study design writes for the design.csv and config of
    now: ConfigError naming the table, line and column of the first difference (nothing is run)."""
    design, expected = tables(study)
    written = study.paths.design_csv
    if not written.is_file() or not pd.read_csv(written).equals(design):
        raise ConfigError(str(written), layout.DESIGN_CSV, "the design of the current config: run ./study design")
    by_table: dict[Path, list[runners.Job]] = {}
    for j in jobs:
        by_table.setdefault(j.table, []).append(j)
    for path in expected:
        if path not in by_table:
            raise ConfigError(str(path), "missing", "every table ./study design writes for this config (its "
                              f"{len(expected[path])} runs are part of the study): run ./study design")
    for path, rows in by_table.items():
        want = expected.get(path)
        if want is None:
            raise ConfigError(str(path), "table", "a table ./study design writes for this config: run ./study design")
        if len(rows) != len(want):
            raise ConfigError(str(path), f"{len(rows)} rows", f"{len(want)} rows (design.csv and replicates)")
        for job, row in zip(rows, want):
            for col in sorted(set(row) | set(job.row)):
                if col not in job.row:
                    raise ConfigError(f"{path}:{job.line}: column {col}", None, f"{row[col]!r} (the column is missing)")
                if col not in row:
                    raise ConfigError(f"{path}:{job.line}: column {col}", job.row[col], "no such column in a design table")
                if job.row[col] != row[col]:
                    raise ConfigError(f"{path}:{job.line}: column {col}", job.row[col],
                                      f"{row[col]!r}, the value of {row['description']} in design.csv and the config")
