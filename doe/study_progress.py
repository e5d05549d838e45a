"""One progress line across a whole ./run_all.sh: runs finished of those the chain plans, and the time
left. For a sequential profile the number of rounds is not known before the set converges, so the
total is counted at the budget (and the line says so); a Latin hypercube's total is its tables' rows.

Time left [s] = the CPU seconds of the runs still to do / workers, each run costed at the mean
cpu_s of the finished runs of its rig; a rig with none finished yet is named, not costed (an auger run
costs 10x a bucket run: no other rig's mean stands for it).
"""
from pathlib import Path

import numpy as np

from core import config, layout, names
from core.config import Config
from core.jsonio import read_json
from core.names import TESTS
from core.study import Study
from postproc.validation import speeds


def planned(cfg: Config, profile: str) -> tuple[dict[str, int], bool]:
    """({rig: runs planned}, at_budget) of the profile's chain: a sequential profile's rounds at the
    budget and its set check on both rigs, or the Latin hypercube and its verification seeds; the
    auger at each validation speed."""
    seq = config.sequential(cfg, profile) if cfg["profiles"][profile]["calibration"] == "sequential" else None
    if seq:
        per_test = seq["budget"] + seq["check"]
    else:
        prof = cfg["profiles"][profile]
        per_test = len(prof["shapes"]) * (prof["doe_points"] + config.replicates(cfg, profile)) \
            + max(config.replicates(cfg, profile), 1)
    return {**{t: per_test for t in TESTS}, "auger": len(speeds(cfg))}, seq is not None


def finished(top: Path) -> dict[str, list[float]]:
    """{rig: [cpu_s of each finished run]} under the results folder `top` (runs/, calibrate/runs/,
    validation/; a run counts once its result.json exists)."""
    out: dict[str, list[float]] = {}
    for folder in (top / layout.RUNS, top / layout.CALIBRATE / layout.RUNS, top / layout.VALIDATION):
        for result in Path(folder).glob(f"*/{names.RESULT}"):
            rig = next((r for r in names.RIGS if r in result.parent.name.split("_")), None)
            if rig:
                out.setdefault(rig, []).append(float(read_json(result).get("cpu_s", 0.0)))
    return out


def line(study: Study, workers: int) -> str:
    """'[study] k of n runs done (...), about T min left on W workers' for the study's results folder."""
    plan, at_budget = planned(study.config, study.profile)
    done = finished(study.paths.root)
    counted = {r: min(len(done.get(r, [])), n) for r, n in plan.items()}
    left = {r: n - counted[r] for r, n in plan.items() if n > counted[r]}
    n_done, total = sum(counted.values()), sum(plan.values())
    scope = "at the budget: the rounds stop earlier once the set converges" if at_budget else "all planned"
    untimed = ", ".join(f"{k} {r} run{'s' * (k != 1)}" for r, k in left.items() if not done.get(r))
    timed = {r: k for r, k in left.items() if done.get(r)}
    if not timed and untimed:
        eta = f"time left unknown until a run of each rig finishes ({untimed} to run)"
    else:
        cpu = sum(k * float(np.mean(done[r])) for r, k in timed.items())
        eta = f"about {cpu / max(workers, 1) / 60:.0f} min left on {workers} worker{'s' * (workers != 1)}" \
            + (f", and {untimed} not costed yet (no run of that rig has finished)" if untimed else "")
    return f"[study] {n_done} of {total} runs done ({scope}), {eta}"
