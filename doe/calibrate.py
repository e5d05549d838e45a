"""`./study calibrate`: the sequential calibration of doe.sequential (Gaussian-process surrogates of
the two angles, batches of Q points aimed at the calibrated set, stop when the set stops moving)
run through the same runners and run folders as `./study run`.

Round r's points are the table batch/<test>_s<shape>_r<rr>.table under results/<profile>/calibrate/,
run <test>_s<shape>_r<rr>_<i>. A killed calibration resumes at its round: the proposals are
deterministic for the seed and the runs before them, so the same tables are written again and
the runner skips every run that finished. A run of the same input that ./study run finished in
results/<profile>/runs is copied, not run again (runs.runners.reuse_finished): round 0 is the
profile's own design when --init equals its doe_points (the default profile's 8), so after
./run_all.sh a calibration starts at round 1 (and ./study run copies round 0's runs the same
way). The seed sd the rounds use is fixed at the first start (seed_sd.json), so a resume
proposes the same points even after ./study analyze has measured the replicates since.
rounds.csv: one row per round (points so far, best match, calibrated-set interval per factor);
calibrate.json: the config hash, the software versions, made_from (core.provenance: the sha256 of the
rounds.csv written with it and, when versus_lhs compared, of that runs.csv), the last round, and beside it the
calibrated set of the profile's own Latin hypercube (results/<profile>/runs.csv, same shape,
same seed sd and GP surrogates) with the points the rounds needed to be as tight (versus_lhs),
and with --check M the set check (set_check: M points of the final set run on both rigs, tables
batch/<test>_s<shape>_check_r<rr>.table, runs <test>_s<shape>_check_r<rr>_<i>).
"""
import contextlib
from collections import Counter
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import pandas as pd

from core import atomic, config, jsonio, layout, names, provenance
from core.names import FACTORS, TESTS
from core.problem import RESPONSE, CalibrationProblem, targets
from core.schema import ConfigError
from core.study import Study
from core.versions import versions
from doe import keeper, sequential
from doe.design import DECIMALS, run_row
from runs import runners
from runs.launch import RunFailed
from runs.tables import write_table

def seed_sd(study: Study, root: str | Path) -> tuple[dict[str, Any], str]:
    """({response: seed-to-seed sd [deg]}, where from) for the study's calibration in `root` (its
    calibrate/ folder, study.paths.calibrate): the one fixed in root/seed_sd.json at its first start; else
    the profile's sequential.seed_sd_deg (the rigs' pooled replicate sd, committed with their reference
    data); else the replicates of ./study analyze in the study's results folder
    (analysis/calibration.json) when they exist, else the lab sd (a conservative stand-in); then fixed
    in seed_sd.json."""
    fixed = Path(root) / layout.SEED_SD_JSON
    if fixed.is_file():
        doc = jsonio.read_json(fixed)
        return doc["sd"], f"{doc['source']}, fixed at the first start ({fixed})"
    cfg = study.config
    seq = config.sequential(cfg, study.profile) or {}
    given = seq.get("seed_sd_deg")
    path = study.paths.calibration_json
    noise = jsonio.read_json(path)["noise"] if path.is_file() else {}
    sds = {r: (noise.get(r) or {}).get("sd") for r in RESPONSE.values()}
    source = f"replicates ({path})"
    if given:
        sds, source = dict(given), seq.get("seed_sd_source", "the profile's seed_sd_deg")
    elif any(sd is None for sd in sds.values()):
        sds, source = {r: t[1] for r, t in targets(cfg).items()}, "lab sd (no replicates analysed yet)"
    Path(root).mkdir(parents=True, exist_ok=True)
    jsonio.write_json(fixed, {"sd": sds, "source": source})
    return sds, source


def lhs_runs(top: str | Path, shape: int) -> tuple[pd.DataFrame, dict[str, Any]] | None:
    """(X factor DataFrame, {response: (n,) angles}) of the shape's Latin hypercube points (point
    p<k>, replicates left out) in top/runs.csv with both angles, or None without such points."""
    path = Path(top) / layout.RUNS_CSV
    if not path.is_file():
        return None
    runs = pd.read_csv(path)
    runs = runs[(runs["shape"] == shape) & runs["point"].astype(str).str.startswith("p")]
    if runs.empty:
        return None
    wide = runs.pivot_table(index="point", columns="test", values="aor_deg").reindex(columns=list(TESTS)).dropna()
    points = runs.drop_duplicates("point").set_index("point").loc[wide.index, list(FACTORS)]
    return points.reset_index(drop=True), {RESPONSE[t]: wide[t].to_numpy() for t in TESTS}


def versus_lhs(records: Sequence[dict[str, Any]], lhs: tuple[pd.DataFrame, Any] | None,
               problem: CalibrationProblem) -> dict[str, Any] | None:
    """The rounds against the Latin hypercube's calibrated set (GP surrogates, the same problem):
    {"lhs_points", "lhs_set" (sequential.set_size), "points_to_lhs_tightness": fewest points from
    which on every round's set is not empty and keeps no more of the box than the LHS's
    (acceptance, the set's volume), None if the last round's does not}; None without LHS points."""
    if lhs is None:
        return None
    X, Y = lhs
    lhs_set = sequential.set_size(X, Y, problem)
    ok = [(r["points"], 0 < r["set"]["acceptance"] <= lhs_set["acceptance"]) for r in records]
    reached = [n for i, (n, _) in enumerate(ok) if all(good for _, good in ok[i:])]
    return {"lhs_points": len(X), "lhs_set": lhs_set, "points_to_lhs_tightness": min(reached, default=None)}


def run_name(test: str, shape: int, tag: str, i: int) -> str:
    """Run i of a calibration table: <test>_s<shape>_<tag>_<ii>, tag r<rr> (round rr) or check_r<rr>."""
    return f"{test}_s{shape}_{tag}_{i:02d}"


def check_tag(last_round: int) -> str:
    """Tag of the set check's runs after round `last_round` (check_r<rr>: a longer calibration's check is new)."""
    return f"check_r{last_round:02d}"


class Rounds:
    """evaluate(points) for doe.sequential.run_rounds: each call is the next round, run on both rigs;
    check(points) runs the set check (set_check) after the last round."""

    def __init__(self, study: Study, shape: int, runner: runners.Runner,
                 density: float | None = None, log: Callable[[str], Any] = print,
                 progress: Callable[[], str] | None = None, keep: keeper.Keeper | None = None) -> None:
        """Rounds under study.paths.calibrate; progress(): a line on the whole study's progress, logged
        after each round (None: none); keep: a doe.keeper.Keeper that keeps every run in the repository as
        it finishes (None: none)."""
        self.cfg, self.profile, self.shape, self.root = study.config, study.profile, shape, study.paths.calibrate
        self.design_runs = study.paths.runs
        self.runner, self.density, self.log, self.round = runner, density, log, 0
        self.progress, self.keep = progress, keep

    def __call__(self, points: pd.DataFrame) -> dict[str, list[float]]:
        out = self._run(points, f"r{self.round:02d}", f"round {self.round}")
        self.round += 1
        return out

    def check(self, points: pd.DataFrame) -> dict[str, list[float]]:
        """The set check's runs, named after the last round (check_r<rr>) so that a longer calibration's
        check is new; point i at seed doe.seed + 1 + i, a seed of no design run (a seed effect shared by
        the rounds' runs does not carry into the check)."""
        seeds = [self.cfg["doe"]["seed"] + 1 + i for i in range(len(points))]
        return self._run(points, check_tag(self.round - 1), "set check", seeds)

    def _run(self, points: pd.DataFrame, tag: str, label: str,
             seeds: list[int] | None = None) -> dict[str, list[float]]:
        points = points[list(FACTORS)].round(DECIMALS)
        seeds = seeds or [self.cfg["doe"]["seed"]] * len(points)
        tables: set[Path] = set()
        for test in TESTS:
            rows = [run_row(run_name(test, self.shape, tag, i), self.shape, self.profile, seed, rec, self.density)
                    for i, (seed, rec) in enumerate(zip(seeds, points.to_dict("records")))]
            tables.add(write_table(self.root / layout.BATCH / f"{test}_s{self.shape}_{tag}.table", rows))
        jobs = [j for j in runners.load_jobs(self.root) if j.table in tables]
        self.log(f"[calibrate] {label}: {len(points)} points on both rigs")
        runners.check_rows(self.cfg, jobs)
        runners.reuse_finished(self.cfg, jobs, self.design_runs)
        with self.keep.keeping(keeper.job_runs(self.cfg, jobs)) if self.keep else contextlib.nullcontext():
            failed = runners.run_design(self.cfg, jobs, self.runner, self.cfg["runner"]["retries"])
        if failed:
            raise RunFailed(f"calibrate {label}: {len(failed)} runs failed, e.g. {failed[0].run_dir / names.LOG}")
        if self.progress:
            self.log(self.progress())
        out: dict[str, list[float]] = {}
        for test in TESTS:
            done = [j for j in jobs if j.test == test]
            out[RESPONSE[test]] = [jsonio.read_json(j.run_dir / names.RESULT)["aor_deg"] for j in done]
        return out


def set_check(records: Sequence[dict[str, Any]], problem: CalibrationProblem, m: int,
              evaluate: Callable[[pd.DataFrame], Mapping[str, Any]]) -> dict[str, Any]:
    """The last round's calibrated set checked on the rigs: its first m sampled points (uniform over
    the set: sequential.set_points with the last round's seed) run by evaluate(points) -> {response:
    (m,) angles [deg]}. A point matches when problem.matches its measured angles: within lab +- k
    sqrt(lab sd^2 + seed sd^2), the band the set is defined by (a run's own seed noise included). Returns
    {"checked": points run, "matched": how many match, "points": [{factor: value, response: measured,
    "pred_<response>": the set's GP mean, "match": bool}]}; an empty set runs nothing."""
    runs = pd.concat([r["new"] for r in records], ignore_index=True)
    factors, responses = problem.factors, problem.responses
    last = problem.reseeded(sequential.round_seed(problem.seed, records[-1]["round"]))
    points = sequential.set_points(runs[factors], {r: runs[r].to_numpy() for r in responses}, last).head(m)
    if points.empty:
        return {"checked": 0, "matched": 0, "points": []}
    points = points.assign(**{f: points[f].round(DECIMALS) for f in factors}).reset_index(drop=True)
    measured = evaluate(points[factors])
    match = problem.matches(measured)
    rows: list[dict[str, Any]] = [
        {**{f: float(points[f][i]) for f in factors}, **{r: float(measured[r][i]) for r in responses},
         **{f"pred_{r}": float(points[f"pred_{r}"][i]) for r in responses}, "match": bool(match[i])}
        for i in range(len(points))]
    return {"checked": len(rows), "matched": int(match.sum()), "points": rows}


def check_tables(root: str | Path, jobs: Sequence[Any]) -> None:
    """Every table the calibration in `root` ran (rounds.csv: both rigs per round; calibrate.json: the
    set check's) is among the tables of `jobs` with its number of runs: ConfigError naming the first
    missing or short one (./study collect counts no calibration that lost runs)."""
    cal, path = Path(root) / layout.CALIBRATE_JSON, Path(root) / layout.ROUNDS_CSV
    if not cal.is_file() or not path.is_file():
        raise ConfigError(str(path if cal.is_file() else cal), "missing", "the files of a finished ./study calibrate: "
                          "run ./study calibrate first")
    doc, rounds = jsonio.read_json(cal), pd.read_csv(path)
    new = rounds["points"].diff().fillna(rounds["points"]).astype(int)
    want = {f"{test}_s{doc['shape']}_r{r:02d}.table": n for r, n in zip(rounds["round"], new) for test in TESTS}
    checked = (doc.get("set_check") or {}).get("checked")
    want.update({f"{test}_s{doc['shape']}_{check_tag(int(rounds['round'].iloc[-1]))}.table": checked for test in TESTS if checked})
    have = Counter(j.table.name for j in jobs)
    for name, n in want.items():
        if have[name] != n:
            raise ConfigError(str(Path(root) / layout.BATCH / name), f"{have[name]} runs" if have[name] else "missing",
                              f"{n} runs, those of rounds.csv and calibrate.json: run ./study calibrate")


def rounds_table(records: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """rounds.csv: round, points so far, best match, calibrated-set interval per factor, converged."""
    return pd.DataFrame([{"round": r["round"], "points": r["points"], "best_match": r["best_match"],
                          "best_z": r["best_z"], **{f"{f}_lo": r["set"]["lo"][f] for f in FACTORS},
                          **{f"{f}_hi": r["set"]["hi"][f] for f in FACTORS},
                          **{f"{f}_frac": r["set"]["frac"][f] for f in FACTORS},
                          "acceptance": r["set"]["acceptance"], "converged": r["converged"]} for r in records])


def calibrate(study: Study, problem: CalibrationProblem, shape: int,
              evaluate: Callable[[pd.DataFrame], Mapping[str, Any]], *, n_init: int, q: int, budget: int, lhs: tuple[pd.DataFrame, Any] | None = None, check: int = 0,
              check_evaluate: Callable[[pd.DataFrame], Mapping[str, Any]] | None = None
              ) -> tuple[list[dict[str, Any]], dict[str, Any] | None, dict[str, Any] | None]:
    """Run the rounds of `problem` (evaluate(points), n_init initial points, then batches of q up to
    `budget` points: sequential.run_rounds), then the set check of `check` points (set_check, run by
    check_evaluate); write rounds.csv and calibrate.json in study.paths.calibrate (versus_lhs with lhs =
    lhs_runs(...)); returns (records, versus_lhs, set_check or None)."""
    records = sequential.run_rounds(evaluate, problem, n_init, q, budget)
    versus = versus_lhs(records, lhs, problem)
    assert not check or check_evaluate, "a set check (check > 0) runs its points by check_evaluate"
    checked = set_check(records, problem, check, check_evaluate) if check and check_evaluate else None
    paths = study.paths
    atomic.write_csv(paths.rounds_csv, rounds_table(records))
    last = records[-1]
    made_from = provenance.record(paths.root, [paths.rounds_csv.relative_to(paths.root),
                                               *([layout.RUNS_CSV] if versus else [])])
    jsonio.write_json(paths.calibrate_json, jsonio.nan_to_null(
        {"profile": study.profile, "config_hash": study.config["_hash"], "versions": versions(),
         "made_from": made_from, "shape": shape, "budget": budget,
         "batch": q, "n_init": n_init, "seed_sd": problem.seed_sd,
         "round": last["round"], "runs": last["points"] * len(TESTS), "points": last["points"],
         "converged": last["converged"],
         "best": last["best"], "set": last["set"], "versus_lhs": versus, "set_check": checked}))
    return records, versus, checked
