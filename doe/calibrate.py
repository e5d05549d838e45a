"""`./study calibrate`: the sequential calibration of doe.sequential (Gaussian-process surrogates of
the two angles, batches of Q points aimed at the calibrated set, stop when the set stops moving)
run through the same runners and run folders as `./study run`.

Round r's points are the table batch/<test>_s<shape>_r<rr>.table under results/<profile>/calibrate/,
run <test>_s<shape>_r<rr>_<i>. A killed calibration resumes at its round: the proposals are
deterministic for the seed and the runs before them, so the same tables are written again and
the runner skips every run that finished. rounds.csv: one row per round (points so far, best
match, calibrated-set interval per factor).
"""
from pathlib import Path

import pandas as pd

from core import jsonio, layout, names
from core.names import FACTORS, TESTS
from doe import sequential
from doe.design import DECIMALS, run_row
from runs import runners
from runs.launch import RunFailed
from runs.tables import write_table

RESPONSE = {test: f"{test}_aor_deg" for test in TESTS}


def targets(cfg):
    """{response: (lab mean, lab sd)} [deg] of the two angles."""
    lab = cfg["lab"]
    return {RESPONSE[t]: (lab[f"{t}_aor_deg"], lab[f"{t}_aor_sd_deg"]) for t in TESTS}


def seed_sd(cfg, root):
    """({response: seed-to-seed sd [deg]}, where from): the replicates of ./study analyze when they
    exist (analysis/calibration.json), else the lab sd (a conservative stand-in)."""
    path = Path(root) / layout.ANALYSIS / "calibration.json"
    noise = jsonio.read_json(path)["noise"] if path.is_file() else {}
    sds = {r: (noise.get(r) or {}).get("sd") for r in RESPONSE.values()}
    if all(sd is not None for sd in sds.values()):
        return sds, f"replicates ({path})"
    return {r: t[1] for r, t in targets(cfg).items()}, "lab sd (no replicates analysed yet)"


class Rounds:
    """evaluate(points) for doe.sequential.run_rounds: each call is the next round, run on both rigs."""

    def __init__(self, cfg, profile, shape, root, runner, density=None, log=print):
        self.cfg, self.profile, self.shape, self.root = cfg, profile, shape, Path(root)
        self.runner, self.density, self.log, self.round = runner, density, log, 0

    def __call__(self, points):
        points = points[list(FACTORS)].round(DECIMALS)
        tables = set()
        for test in TESTS:
            rows = [run_row(f"{test}_s{self.shape}_r{self.round:02d}_{i:02d}", self.shape, self.profile,
                            self.cfg["doe"]["seed"], rec, self.density) for i, rec in enumerate(points.to_dict("records"))]
            tables.add(write_table(self.root / layout.BATCH / f"{test}_s{self.shape}_r{self.round:02d}.table", rows))
        jobs = [j for j in runners.load_jobs(self.root) if j.table in tables]
        self.log(f"[calibrate] round {self.round}: {len(points)} points on both rigs")
        runners.check_rows(self.cfg, jobs)
        failed = runners.run_design(self.cfg, jobs, self.runner, self.cfg["runner"]["retries"])
        if failed:
            raise RunFailed(f"calibrate round {self.round}: {len(failed)} runs failed, e.g. {failed[0].run_dir / names.LOG}")
        self.round += 1
        out = {}
        for test in TESTS:
            done = [j for j in jobs if j.test == test]
            out[RESPONSE[test]] = [jsonio.read_json(j.run_dir / names.RESULT)["aor_deg"] for j in done]
        return out


def rounds_table(records):
    """rounds.csv: round, points so far, best match, calibrated-set interval per factor, converged."""
    return pd.DataFrame([{"round": r["round"], "points": r["points"], "best_match": r["best_match"],
                          "best_z": r["best_z"], **{f"{f}_lo": r["set"]["lo"][f] for f in FACTORS},
                          **{f"{f}_hi": r["set"]["hi"][f] for f in FACTORS},
                          **{f"{f}_frac": r["set"]["frac"][f] for f in FACTORS},
                          "acceptance": r["set"]["acceptance"], "converged": r["converged"]} for r in records])


def calibrate(cfg, profile, shape, budget, q, n_init, root, evaluate, sds):
    """Run the rounds, write rounds.csv and calibrate.json under `root`; returns the records."""
    bounds = {f: tuple(cfg["doe"]["bounds"][f]) for f in FACTORS}
    records = sequential.run_rounds(evaluate, bounds, targets(cfg), sds, n_init, q, budget, cfg["doe"]["seed"])
    rounds_table(records).to_csv(Path(root) / "rounds.csv", index=False)
    last = records[-1]
    jsonio.write_json(Path(root) / "calibrate.json", jsonio.nan_to_null(
        {"profile": profile, "shape": shape, "budget": budget, "batch": q, "n_init": n_init, "seed_sd": sds,
         "runs": last["points"] * len(TESTS), "points": last["points"], "converged": last["converged"],
         "best": last["best"], "set": last["set"]}))
    return records
