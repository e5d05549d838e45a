"""Does a shared fill bias the calibration tests? (`./study fill-bias`)

For each seed, one fill is made with the config's pair friction (as `./study
design` makes the shared fills), then both corners of the friction bounds
(all four factors at their low, then at their high bound) run twice on each
test: from that shared fill and from a fill of their own poured with the
corner's friction. The shared fill is accepted at a corner when the mean
paired difference of the angle (shared - own) is smaller than the
seed-to-seed standard deviation of the own-fill angles.
"""
from typing import Iterable, Sequence

import pandas as pd

from core import layout, names
from core.config import Config
from core.jsonio import read_json
from core.names import TESTS
from core.study import Study
from doe.design import clear_tables, corners, fill_row, run_row
from runs.runners import Job, is_done
from runs.tables import write_table

MODES = ("own", "shared")


def write(study: Study, shape: int, seeds: Sequence[int], density: float | None = None) -> None:
    """Fill and run tables under fill_bias/batch (batch/fills: one fill per test and seed);
    density [kg/m3] when not the config's."""
    cfg, profile, root = study.config, study.profile, study.paths.fill_bias
    clear_tables(root)
    for test in TESTS:
        fills = [dict(fill_row(test, shape, profile, seed, density), description=f"{test}_s{shape}_seed{seed}_fill",
                      out=f"fills/{test}_s{shape}_seed{seed}_fill") for seed in seeds]
        write_table(root / layout.BATCH / layout.FILLS / f"{test}_s{shape}.table", fills)
        for mode in MODES:
            rows = []
            for seed, fill in zip(seeds, fills):
                for corner, values in corners(cfg).items():
                    rows.append(run_row(f"{test}_s{shape}_{corner}_seed{seed}_{mode}", shape, profile, seed, values,
                                        density, f"{fill['out']}/fill.npz" if mode == "shared" else None))
            write_table(root / layout.BATCH / f"{test}_s{shape}_{mode}.table", rows)


def angles(cfg: Config, jobs: Iterable[Job]) -> pd.DataFrame:
    """One row per finished run: test, corner, seed, mode, aor_deg, fill bulk density, CPU s."""
    rows = []
    for j in jobs:
        if j.is_fill or not is_done(j, cfg):
            continue
        _, _, corner, seed, mode = j.name.split("_")
        res = read_json(j.run_dir / names.RESULT)
        rows.append({"test": j.test, "corner": corner, "seed": int(seed[4:]), "mode": mode, "aor_deg": res["aor_deg"],
                     "fill_bulk_density_kg_m3": res["fill_bulk_density_kg_m3"], "cpu_s": res["cpu_s"]})
    return pd.DataFrame(rows)


def verdict(runs: pd.DataFrame) -> pd.DataFrame:
    """Per test and corner: own-fill mean and seed sd, shared-fill mean, mean and sd of the paired
    difference, CPU ratio shared / own, and whether |mean difference| < own sd."""
    out = []
    for (test, corner), g in runs.groupby(["test", "corner"], sort=False):
        w = g.pivot(index="seed", columns="mode", values="aor_deg").dropna()
        cpu = g.groupby("mode").cpu_s.mean()
        diff = w["shared"] - w["own"]
        sd = w["own"].std(ddof=1)
        out.append({"test": test, "corner": corner, "seeds": len(w), "own_mean_deg": w["own"].mean(),
                    "own_seed_sd_deg": sd, "shared_mean_deg": w["shared"].mean(), "diff_mean_deg": diff.mean(),
                    "diff_sd_deg": diff.std(ddof=1), "cpu_shared_over_own": cpu.get("shared") / cpu.get("own"),
                    "within_scatter": bool(abs(diff.mean()) < sd)})
    return pd.DataFrame(out)
