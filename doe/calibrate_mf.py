"""`./study calibrate --low-fidelity LOW`: the two-fidelity calibration of doe.multifidelity run on
the rigs, as a campaign across machines.

Committed runs are read from the study's reference folder (layout.reference_dir, "reference/" below) and
the campaign folder, those of the study's material only (core.reference.usable).
Low fidelity: the finished runs of profile LOW (results/LOW/calibrate/runs, results/LOW/runs and those
kept in reference/*/LOW_s<shape>/, each once; doe.committed.runs_table drops other physics), with
the seed sd LOW's calibration fixed (results/LOW/calibrate/seed_sd.json, doe.calibrate.seed_sd).
High fidelity (the profile given, e.g. paper): round 0 is the full-size runs committed in reference/
(<rig>_<point>_s<shape>[_seed<k>]/ of that profile, and any run in the campaign folder that no round
made); round r's points are runs <test>_s<shape>_mf_r<rr>_<i> at fresh seeds (doe.seed + 1000 +
100 r + i) under results/<profile>/calibrate_mf/.
The campaign folder (default reference/<profile>_calibration/s<shape>/): rounds.json (each round's
points and seeds, written before its runs start) and every finished run (doe.committed.commit, as it
finishes: doe.keeper). On a new machine the same command
reads rounds.json and the committed runs, copies every run whose committed copy has the same
parameters and physics hash, and runs only the rest.
The full-size seed sd: fixed at the first start in the campaign folder's seed_sd.json (so that every
machine proposes from the same band), the pooled sd of the round-0 points run at 2+ seeds where that
gives 2+ degrees of freedom, else the lab sd; delete that file to adopt seeds measured since.
"""
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from core import jsonio, layout, names, reference
from core.config import Config
from core.names import FACTORS, TESTS
from core.study import Study
from core.versions import versions
from doe import committed, keeper, multifidelity, validate_set
from core.problem import RESPONSE, CalibrationProblem, targets
from doe.cost import calibration_core_hours
from doe.design import DECIMALS, run_row
from runs import folder, runners
from runs.launch import RunFailed
from runs.tables import write_table

SEED_OFFSET = 1000


def campaign_dir(cfg: Config, profile: str, shape: int) -> Path:
    """Default campaign folder: reference/<profile>_calibration/s<shape>."""
    return layout.reference_dir(cfg) / f"{profile}_calibration" / f"s{shape}"


def is_round_run(name: str) -> bool:
    return "_mf_r" in name


def reference_folders(cfg: Config, shape: int, campaign: str | Path) -> list[Path]:
    """The committed full-size runs of round 0 of the study's material: reference/<rig>_*_s<shape>[_seed<k>]
    and the campaign's own."""
    refs = [d for t in TESTS for pattern in (f"{t}_*_s{shape}", f"{t}_*_s{shape}_seed*")
            for d in sorted(layout.reference_dir(cfg).glob(pattern))]
    own = [d for d in sorted(Path(campaign).glob("*")) if d.is_dir() and not is_round_run(d.name)]
    return reference.usable(cfg, refs + own)


def low_data(study: Study, shape: int) -> tuple[dict[str, tuple[pd.DataFrame, np.ndarray]], pd.DataFrame]:
    """({response: (X, y)}, committed.runs_table) of the low-fidelity runs (module doc) of `study`, the
    low-fidelity profile's (results/LOW: Study.sibling); ConfigError without 3 runs on each rig."""
    from core.schema import ConfigError
    cfg, low_profile, paths = study.config, study.profile, study.paths
    found = [d for base in (paths.calibrate / layout.RUNS, paths.runs) if base.is_dir()
             for d in sorted(base.iterdir())]
    found += reference.usable(cfg, [p.parent for p in sorted(layout.reference_dir(cfg).glob(
        f"*/{low_profile}_s{shape}/**/{names.RESULT}"))])
    table = committed.runs_table(cfg, found, low_profile, shape).drop_duplicates(["rig", *FACTORS, "seed"])
    low = committed.low_runs(table)
    if set(low) != set(RESPONSE.values()) or min(len(y) for _, y in low.values()) < 3:
        raise ConfigError("--low-fidelity", low_profile, f"a profile with 3+ finished runs of shape {shape} on both "
                          f"rigs under {paths.root} (run ./study calibrate --profile {low_profile} --shape {shape} "
                          "first)")
    return low, table


def high_seed_sd(cfg: Config, campaign: str | Path, round0: pd.DataFrame) -> tuple[dict[str, float], str]:
    """({response: full-size seed sd [deg]}, source) (module doc)."""
    fixed = Path(campaign) / layout.SEED_SD_JSON
    if fixed.is_file():
        doc = jsonio.read_json(fixed)
        return doc["sd"], f"{doc['source']}, fixed at the first start ({fixed})"
    pooled, dof = committed.pooled_seed_sd(round0)
    sds = {r: pooled[r] if dof.get(r, 0) >= 2 else t[1] for r, t in targets(cfg).items()}
    source = "; ".join(f"{r}: pooled sd of {dof[r] + 1}+ full-size seeds" if dof.get(r, 0) >= 2 else
                       f"{r}: lab sd (fewer than 3 full-size seeds at a point)" for r in sds)
    Path(campaign).mkdir(parents=True, exist_ok=True)
    jsonio.write_json(fixed, {"sd": sds, "source": source, "dof": dof})
    return sds, source


class Rounds:
    """evaluate(points, r) for doe.multifidelity.run_rounds: round r's points on both rigs at full size,
    committed as they finish; state() the rounds committed so far."""

    def __init__(self, study: Study, shape: int, campaign: str | Path, runner: runners.Runner, command: str,
                 density: float | None = None, log: Callable[[str], Any] = print) -> None:
        """Rounds under study.paths.calibrate_mf, committed to the campaign folder `campaign`."""
        self.cfg, self.profile, self.shape, self.root = study.config, study.profile, shape, study.paths.calibrate_mf
        self.campaign, self.runner, self.command, self.density, self.log = Path(campaign), runner, command, density, log

    def plan(self) -> list[dict[str, Any]]:
        path = self.campaign / layout.ROUNDS_JSON
        return jsonio.read_json(path)["rounds"] if path.is_file() else []

    def _seeds(self, points: pd.DataFrame, r: int) -> list[int]:
        planned = {p["round"]: p for p in self.plan()}
        if r in planned:
            return planned[r]["seeds"]
        seeds = [self.cfg["doe"]["seed"] + SEED_OFFSET + 100 * r + i for i in range(len(points))]
        rounds = [*self.plan(), {"round": r, "points": points.to_dict("records"), "seeds": seeds}]
        self.campaign.mkdir(parents=True, exist_ok=True)
        jsonio.write_json(self.campaign / layout.ROUNDS_JSON, {"profile": self.profile, "shape": self.shape, "rounds": rounds})
        return seeds

    def name(self, test: str, r: int, i: int) -> str:
        return f"{test}_s{self.shape}_mf_r{r:02d}_{i:02d}"

    def state(self) -> pd.DataFrame | None:
        """The planned rounds' rows: factors, round, each response where its run finished (local or committed)."""
        rows = []
        for p in self.plan():
            for i, point in enumerate(p["points"]):
                row = {**point, multifidelity.ROUND: p["round"]}
                for test in TESTS:
                    name = self.name(test, p["round"], i)
                    done = [d for d in (self.root / layout.RUNS / name, self.campaign / name) if folder.finished(d)]
                    row[RESPONSE[test]] = jsonio.read_json(done[0] / names.RESULT)["aor_deg"] if done else np.nan
                rows.append(row)
        return pd.DataFrame(rows) if rows else None

    def __call__(self, points: pd.DataFrame, r: int) -> dict[str, list[float]]:
        points = points[list(FACTORS)].round(DECIMALS).reset_index(drop=True)
        seeds = self._seeds(points, r)
        tables: set[Path] = set()
        for test in TESTS:
            rows = [run_row(self.name(test, r, i), self.shape, self.profile, seed, rec, self.density)
                    for i, (seed, rec) in enumerate(zip(seeds, points.to_dict("records")))]
            tables.add(write_table(self.root / layout.BATCH / f"{test}_s{self.shape}_mf_r{r:02d}.table", rows))
        jobs = [j for j in runners.load_jobs(self.root) if j.table in tables]
        self.log(f"[calibrate] full-size round {r}: {len(points)} points on both rigs")
        runners.check_rows(self.cfg, jobs)
        with keeper.Keeper(self.cfg, self.campaign, self.command, log=self.log).keeping(keeper.job_runs(self.cfg, jobs)):
            failed = runners.run_design(self.cfg, jobs, self.runner, self.cfg["runner"]["retries"])
        if failed:
            raise RunFailed(f"calibrate round {r}: {len(failed)} runs failed, e.g. {failed[0].run_dir / names.LOG}")
        return {RESPONSE[t]: [jsonio.read_json(j.run_dir / names.RESULT)["aor_deg"] for j in jobs if j.test == t]
                for t in TESTS}


def high_table(cfg: Config, profile: str, shape: int, campaign: str | Path) -> pd.DataFrame:
    """committed.runs_table of every full-size run: round 0's and the rounds' committed ones."""
    rounds = reference.usable(cfg, [d for d in sorted(Path(campaign).glob("*_mf_r*")) if d.is_dir()])
    return committed.runs_table(cfg, reference_folders(cfg, shape, campaign) + rounds, profile, shape)


def affordable(cfg: Config, profile: str, shape: int, campaign: str | Path,
               core_hours: float) -> Callable[[int], bool]:
    """afford(q) for run_rounds: the full-size core-hours spent so far (cpu_s of the committed runs)
    plus q points at their mean cost per point stay within core_hours."""
    def afford(q: int) -> bool:
        table = high_table(cfg, profile, shape, campaign)
        per_point = committed.points(table)["cpu_s"].mean() / 3600.0
        return table["cpu_s"].sum() / 3600.0 + q * per_point <= core_hours
    return afford


def rounds_table(records: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    """rounds.csv: round, high points, chosen forms, set check, per-factor set interval, acceptance."""
    return pd.DataFrame([{"round": r["round"], "points": r["points"],
                          **{f"form_{k}": v for k, v in r["forms"].items()},
                          "checked": r["check"]["checked"], "matched": r["check"]["matched"],
                          **{f"{f}_{e}": r["set"][e][f] for e in ("lo", "hi") for f in FACTORS},
                          "acceptance": r["set"]["acceptance"], "converged": r["converged"], "done": r["done"]}
                         for r in records])


def summary(cfg: Config, profile: str, low_profile: str, shape: int, records: Sequence[Mapping[str, Any]],
            problem: CalibrationProblem, sds_low: Mapping[str, float], high: pd.DataFrame, low: pd.DataFrame,
            budget: int, core_hours: float, rate: float | None = None) -> dict[str, Any]:
    """calibrate.json of the two-fidelity calibration of `problem` (core.problem.CalibrationProblem, the
    full-size seed sd; sds_low the reduced rigs'); high / low: committed.runs_table of the full-size
    and the low-fidelity runs (their cpu_s: the cost); rate: doe.cost's throughput (the LHS's estimate).
    Beside the last round: where the paper's Table 2
    optimum lies relative to the set (multifidelity.at_point), the full-size seed noise (pooled sd of
    the points run at 2+ seeds, degrees of freedom), every round's rounds.csv row and the points
    ./study validate-set runs the full-size auger at (doe.validate_set.choose, from the last round's set)."""
    last = records[-1]
    lhs, _ = calibration_core_hours(cfg, profile, shape, rate=rate)
    noise, dof = committed.pooled_seed_sd(committed.points(high))
    table2 = {f: float(v) for f, v in cfg["paper_dem"]["optimum"].items()}
    spent = {"high": float(high["cpu_s"].sum()) / 3600.0, "high_runs": len(high),
             "low": float(low["cpu_s"].sum()) / 3600.0, "low_runs": len(low), "budget": core_hours}
    return jsonio.nan_to_null({
        "profile": profile, "low_fidelity": low_profile, "config_hash": cfg["_hash"], "versions": versions(),
        "shape": shape, "budget_points": budget, "seed_sd": problem.seed_sd, "seed_sd_low": sds_low, "rounds": len(records),
        "points": last["points"], "done": last["done"], "converged": last["converged"], "set": last["set"],
        "forms": last["forms"], "cv": last["cv"], "set_check": last["check"],
        "table2": multifidelity.at_point(last["models"], table2, problem, last["set"]),
        "validation_points": validate_set.choose(last["kept"], last["set"], last["check"]["points"], problem, table2),
        "seed_noise": {"sd": noise, "dof": dof}, "cost_core_h": {**spent, "lhs_estimate": lhs},
        "rounds_table": rounds_table(records).to_dict("records")})
