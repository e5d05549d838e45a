"""Seeded Latin hypercube over the four friction parameters and the yade-batch
tables of a profile (§DEM material properties initialization: 27 points,
the same for every shape and both tests).
"""
from pathlib import Path

import pandas as pd
from scipy.stats import qmc

from core import layout
from core.names import FACTORS, TESTS
from doe.density import profile_density
from runs.tables import write_table

DECIMALS = 6


def sample(bounds, n, seed):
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


def run_id(test, shape, point):
    """Name of one run, e.g. bucket_s2_p07."""
    return f"{test}_s{shape}_{point}"


def density_column(density):
    """Table column of a particle density [kg/m3] that is not the config's (None: no column)."""
    return {} if density is None else {"density_kg_m3": float(density)}


def clear_tables(root):
    """Remove the tables under root/batch and root/batch/fills (a shape dropped from a profile must not run)."""
    batch = Path(root) / layout.BATCH
    for old in [*batch.glob("*_s*.table"), *(batch / layout.FILLS).glob("*_s*.table")]:
        old.unlink()


def fill_row(test, shape, profile, seed, density=None):
    """yade-batch row of the fill shared by a (test, shape) table: made with the config's pair friction."""
    return {"description": f"{test}_s{shape}_fill", "shape": int(shape), "profile": profile, "seed": int(seed),
            **density_column(density), "save_fill": 1, "out": f"fills/{test}_s{shape}_fill"}


def run_row(rid, shape, profile, seed, factors, density=None, fill=None):
    """yade-batch row of run `rid` at `factors` {factor: value}; density [kg/m3] when not the config's;
    fill: the fill.npz it starts from (relative to the results folder), None = it pours its own."""
    return {"description": rid, "shape": int(shape), "profile": profile, "seed": int(seed),
            **{f: float(factors[f]) for f in FACTORS}, **density_column(density),
            **({"fill_file": fill} if fill else {}), "out": f"{layout.RUNS}/{rid}"}


def table_rows(design, test, shape, profile, seed, density=None, fill=None):
    """yade-batch rows of one (test, shape) table, one per design point (run_row)."""
    return [run_row(run_id(test, shape, rec["point"]), shape, profile, seed, rec, density, fill)
            for rec in design.to_dict("records")]


def write(cfg, profile, root):
    """design.csv and batch/<test>_s<shape>.table under `root` (and with doe.fill = "shared" the
    fill each of them starts from, batch/fills/<test>_s<shape>.table); returns {table path: rows}."""
    prof, root = cfg["profiles"][profile], Path(root)
    design = sample(cfg["doe"]["bounds"], prof["doe_points"], cfg["doe"]["seed"])
    density = {shape: profile_density(cfg, profile, shape, root) for shape in prof["shapes"]}   # fails first
    root.mkdir(parents=True, exist_ok=True)
    design.to_csv(root / layout.DESIGN_CSV, index=False)
    clear_tables(root)
    tables, seed, shared = {}, cfg["doe"]["seed"], cfg["doe"]["fill"] == "shared"
    for test in TESTS:
        for shape in prof["shapes"]:
            fill = None
            if shared:
                row = fill_row(test, shape, profile, seed, density[shape])
                write_table(root / layout.BATCH / layout.FILLS / f"{test}_s{shape}.table", [row])
                fill = f"{row['out']}/fill.npz"
            rows = table_rows(design, test, shape, profile, seed, density[shape], fill)
            tables[write_table(root / layout.BATCH / f"{test}_s{shape}.table", rows)] = rows
    return design, tables
