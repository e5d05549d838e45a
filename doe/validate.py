"""`./study validate`, the runs: the auger at the config's speeds ([lab].mass_flow_kg_s keys) at the
validation point, and verification runs (bucket, anchor) where no run at that point exists yet, into
results/<profile>/validation/<name>/ (skipped when finished with the same physics), `jobs` at a time;
postproc.validation summarises them.

The validation point: for a Latin hypercube profile, the desirability optimum of ./study analyze,
verified at the design seed and, with [doe] replicates = R, R - 1 more seeds; for a sequential
profile, chosen from the calibrated set of ./study calibrate (sequential_point), whose set check
runs at that point are its verification.
"""
import contextlib
from math import hypot
from pathlib import Path
from typing import Any, Callable, Mapping

from core import config, layout
from core.config import Config
from core.names import FACTORS, TESTS
from core.params import child_input, steel_from_acrylic
from core.problem import targets
from core.study import Study
from doe.calibrate import check_tag, run_name
from doe.density import profile_density
from doe.keeper import Keeper
from postproc.validation import speeds
from runs.launch import run_many
from runs.watch import Limits

SEQUENTIAL_RULE = ("the point of the set check (points drawn from the calibrated set, run at fresh seeds) whose "
                   "measured angles lie nearest both lab targets: the smallest largest |measured - lab| / "
                   "sqrt(lab sd^2 + seed sd^2); its set-check runs are its verification")
EMPTY_RULE = ("the calibrated set is EMPTY (nothing matched both lab targets when the budget was spent): the run "
              "point of the rounds nearest both lab targets (calibrate.json best), verified by its own runs")


def worst_z(lab: Mapping[str, tuple[float, float]], seed_sd: Mapping[str, float], measured: Mapping[str, float]) -> float:
    """Largest |measured - lab| / sqrt(lab sd^2 + seed sd^2) over the angles [-]; lab {response: (mean, sd)} [deg]."""
    return max(abs(measured[r] - mean) / hypot(sd, seed_sd[r]) for r, (mean, sd) in lab.items())


def sequential_point(cfg: Config, cal: Mapping[str, Any]) -> tuple[dict[str, float], str, dict[str, str] | None]:
    """(point {factor: value}, rule text, {test: run folder relative to the results folder} of its
    verification runs, or None when they must be run) of the calibration `cal` (calibrate.json)."""
    checked = (cal.get("set_check") or {}).get("points") or []
    if not checked:
        return {f: float(cal["best"][f]) for f in FACTORS}, EMPTY_RULE, None

    i = min(range(len(checked)), key=lambda k: worst_z(targets(cfg), cal["seed_sd"], checked[k]))
    runs = {test: f"{layout.CALIBRATE}/{layout.RUNS}/{run_name(test, cal['shape'], check_tag(cal['round']), i)}"
            for test in TESTS}
    return {f: float(checked[i][f]) for f in FACTORS}, SEQUENTIAL_RULE, runs


def run_specs(study: Study, optimum: Mapping[str, float], shape: int, seed: int,
              verify: bool = True) -> dict[str, tuple[str, dict[str, Any]]]:
    """{run name: (rig, explicit parameters)} of the study's validation runs (verify: with verification
    runs; their replicate seeds for a Latin hypercube profile only)."""
    cfg, profile = study.config, study.profile
    rho = profile_density(study, shape)
    base = {"profile": profile, "shape": int(shape), "seed": int(seed), **optimum,
            **({} if rho is None else {"density_kg_m3": rho})}
    specs = {}
    reps = 1 if study.calibrates_sequentially else config.replicates(cfg, profile)
    for test in TESTS if verify else ():     # verify_<test> at the design seed, then the replicates' seeds
        specs[f"verify_{test}"] = (test, base)
        for k in range(1, reps):
            specs[f"verify_{test}_seed{seed + k}"] = (test, {**base, "seed": int(seed + k)})
    steel = steel_from_acrylic(cfg, optimum["ca_stat"], optimum["ca_roll"])
    for rpm in speeds(cfg):
        specs[f"auger_{rpm}"] = ("auger", {**base, **steel, "rpm": float(rpm)})
    return specs


def run_all(cfg: Config, root: str | Path, specs: Mapping[str, tuple[str, Mapping[str, Any]]], jobs: int = 1,
            log: Callable[[str], Any] = print, keep: Keeper | None = None,
            after: Mapping[str, str] | None = None, threads: int = 1) -> dict[str, int]:
    """Run the validation runs not yet finished, `jobs` at a time on `threads` of YADE's threads each, the
    augers (the longest) first (keep: a doe.keeper.Keeper that keeps each in the repository as it ends;
    after: {run: the run it needs}, started once that one is kept, runs.launch.run_many); returns
    {name: exit code}."""
    docs = {name: child_input(cfg, rig, explicit, name) for name, (rig, explicit) in specs.items()}
    order = sorted(docs, key=lambda n: docs[n]["rig"] != "auger")
    base = Path(root) / layout.VALIDATION
    ended = (lambda name, code: keep.commit([(base / name, docs[name])])) if keep else None
    with keep.keeping([(base / n, docs[n]) for n in order]) if keep else contextlib.nullcontext():
        return run_many({n: docs[n] for n in order}, base, Limits.of(cfg), root, jobs, "validate", log, after, ended,
                        threads)
