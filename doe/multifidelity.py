"""Two-fidelity sequential calibration: the reduced rigs' runs explore, a few full-size runs correct
and check (postproc.multifidelity: high = rho * low + delta per angle).

low: {response: (X factor DataFrame, y (n,))} of the low-fidelity runs (the reduced-rig calibration),
fitted once to one GP per response (doe.sequential's GPs, white-noise floor at seed_sd_low).
Round 0 is the high-fidelity runs given (the committed full-size references); round r + 1 runs q
points drawn uniformly from round r's calibrated set (calibrated_set of the two-fidelity models,
band lab +- K sqrt(lab_sd^2 + seed_sd^2), seed_sd the full-size seed sd), spread as doe.sequential
spreads a batch, each at a fresh seed; an empty set falls back to doe.sequential's acquisition.
Set check after each round: of the points the rounds drew (rounds >= 1) that the current set keeps,
the last CHECK_M are checked: a point matches when both measured angles lie within the band.
Stop after the round whose check passes (>= CHECK_K of CHECK_M match) and whose set stopped moving
(doe.sequential.converged), or when the budget (high points, round 0 included) is spent or
afford(q) says the next round costs too much.
Units as doe.sequential: factors in their own units, angles in deg.
"""
from dataclasses import replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.stats import binomtest

from core.problem import CalibrationProblem
from doe import sequential
from postproc import multifidelity
from postproc.calibrated_set import calibrated_set

CHECK_M, CHECK_K = 6, 5   # set check: the last 6 points drawn from the sets that the final set keeps, 5 must match
ROUND = sequential.ROUND


def low_models(low: Mapping[str, tuple[pd.DataFrame, Any]], problem: CalibrationProblem) -> dict[str, Any]:
    """{response: GP surrogate of the low-fidelity runs} (doe.sequential's GP, noise floor at problem.seed_sd:
    the reduced rigs')."""
    return {r: sequential.fit_models(X[problem.factors], {r: y}, problem)[r] for r, (X, y) in low.items()}


def high_models(lows: Mapping[str, Any], runs: pd.DataFrame,
                problem: CalibrationProblem) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]]]:
    """({response: TwoFidelity fitted to the runs with that response measured}, {response: LOO table
    rows}) of the high-fidelity runs (factor columns, response columns; NaN where a rig was not run)."""
    models, cv = {}, {}
    for r, low in lows.items():
        rows = runs[np.isfinite(runs[r].to_numpy(dtype=float))]
        models[r], table = multifidelity.fit(low, rows[problem.factors], rows[r].to_numpy(dtype=float),
                                             problem.seed_sd[r], problem.seed)
        cv[r] = table.to_dict("records")
    return models, cv


def set_check(models: Mapping[str, Any], runs: pd.DataFrame, problem: CalibrationProblem, m: int = CHECK_M,
              k: int = CHECK_K) -> dict[str, Any]:
    """The full-size set check from the rounds' own runs: of the points drawn from the sets (round >= 1)
    that the current set keeps (sequential.z_max <= problem.k), the last m; a point matches when
    problem.matches its measured angles; {"checked", "matched", "ci95" (Clopper-Pearson interval of
    the match rate), "passed" (m checked, >= k matched), "points" (their factors, measured angles,
    round, match)}."""
    responses = problem.responses
    drawn = runs[(runs[ROUND] >= 1) & np.all([np.isfinite(runs[r].to_numpy(dtype=float)) for r in responses], axis=0)]
    kept = drawn[sequential.z_max(models, drawn, problem) <= problem.k].tail(m) if len(drawn) else drawn
    hit = problem.matches({r: kept[r] for r in responses}) if len(kept) else np.zeros(0, bool)
    ci = binomtest(int(hit.sum()), len(kept)).proportion_ci(0.95) if len(kept) else None
    return {"checked": len(kept), "matched": int(hit.sum()), "ci95": [ci.low, ci.high] if ci else None,
            "passed": len(kept) >= m and int(hit.sum()) >= k,
            "points": kept.assign(match=hit).to_dict("records")}


def propose(models: Mapping[str, Any], runs: pd.DataFrame, problem: CalibrationProblem, q: int,
            kept: pd.DataFrame | None = None) -> pd.DataFrame:
    """q points (factor DataFrame) drawn uniformly from the current calibrated set (kept: its sample,
    calibrated_set(models, problem)["accepted"], in drawn order), each farther than sequential.RADIUS from
    the others and the runs (relevance-weighted unit coordinates, radius halved where crowded); an empty
    set: doe.sequential's acquisition over the box."""
    bounds = problem.bounds
    X = runs[list(bounds)]
    kept = calibrated_set(models, problem)["accepted"] if kept is None else kept
    if len(kept) < q:
        return sequential._propose(models, X, problem, q)
    w = sequential._relevance(models, X, bounds)
    cand = kept[list(bounds)]
    picked = sequential._spread(-np.arange(len(cand), dtype=float), sequential._unit(cand, bounds) * w,
                                sequential._unit(X, bounds) * w, q, sequential.RADIUS)
    return cand.iloc[picked].reset_index(drop=True)


def _record(r: int, runs: pd.DataFrame, new: pd.DataFrame, models: Mapping[str, Any],
            cv: Mapping[str, list[dict[str, Any]]], problem: CalibrationProblem,
            history: Sequence[dict[str, Any]]) -> dict[str, Any]:
    out = calibrated_set(models, problem)
    size = sequential.size_of(out)
    check = set_check(models, runs, problem)
    converged = sequential.converged([*history, size])
    return {"round": r, "points": len(runs), "new": new, "set": size, "forms": {k: next(
        row["form"] for row in rows if row["best"]) for k, rows in cv.items()}, "cv": cv, "check": check,
        "converged": converged, "done": converged and check["passed"], "models": models, "kept": out["accepted"]}


def at_point(models: Mapping[str, Any], point: Mapping[str, float], problem: CalibrationProblem,
             kept: Mapping[str, Any]) -> dict[str, Any]:
    """Where a point (e.g. the paper's Table 2 optimum) lies relative to the set: per response the
    two-fidelity mean, sd and z = (mean - lab) / sqrt(lab_sd^2 + seed_sd^2 + sd^2); "in_set" (every
    |z| <= problem.k) and, per factor, whether its value lies within the set's interval (kept: set_size)."""
    X = pd.DataFrame([point])
    out = {"point": dict(point), "in_set": bool(sequential.z_max(models, X, problem)[0] <= problem.k)}
    for r, (lab, lab_sd) in problem.targets.items():
        mean, sd = (float(v[0]) for v in models[r].predict(X[models[r].factors], return_std=True))
        z = (mean - lab) / float(np.sqrt(lab_sd ** 2 + problem.seed_sd[r] ** 2 + sd ** 2))
        out[r] = {"pred": mean, "sd": sd, "z": z}
    out["within_interval"] = {f: bool(kept["lo"][f] <= v <= kept["hi"][f]) for f, v in point.items()}
    return out


def _round(r: int, state: pd.DataFrame | None, evaluate: Callable[[pd.DataFrame, int], Mapping[str, Any]],
           points: Callable[[], pd.DataFrame], responses: Sequence[str]) -> pd.DataFrame:
    """Rows of round r: the state's (evaluated only where a response is missing), else points() evaluated."""
    known = state[state[ROUND] == r] if state is not None and len(state) else None
    if known is not None and len(known):
        pts = known.drop(columns=[c for c in known.columns if c in responses or c == ROUND]).reset_index(drop=True)
        if all(c in known for c in responses) and np.isfinite(known[responses].to_numpy(dtype=float)).all():
            return known.reset_index(drop=True)
    else:
        pts = points()
    out = evaluate(pts, r)
    return pts.assign(**{name: np.asarray(out[name], dtype=float) for name in responses}, **{ROUND: r})


def run_rounds(evaluate: Callable[[pd.DataFrame, int], Mapping[str, Any]], low: Mapping[str, tuple[pd.DataFrame, Any]],
               high: pd.DataFrame, problem: CalibrationProblem, seed_sd_low: Mapping[str, float], q: int, budget: int,
               state: pd.DataFrame | None = None, afford: Callable[[int], bool] | None = None) -> list[dict[str, Any]]:
    """Run the two-fidelity rounds (module doc); one record per round, round 0 the given high runs.

    evaluate(points, r) -> {response: (n,)} runs round r's points at full size (factor DataFrame);
    high: DataFrame of the high-fidelity runs so far (factor and response columns, NaN where a rig
    was not run); problem: core.problem.CalibrationProblem with the full-size rigs' seed_sd, seed_sd_low
    {response: sd} the reduced rigs'; budget: most high points, round 0 included; afford(q) -> bool, optional:
    False stops before a round. Resuming: state = the rounds' rows (factor columns, ROUND, responses
    where known); a round in it is not proposed again and evaluated only where a response is missing.
    Record: {"round", "points" (high points so far), "new" (the round's rows), "set"
    (sequential.set_size's dict), "forms" {response: chosen form}, "cv" {response: LOO rows},
    "check" (set_check), "converged" (set moved < 10 % twice), "done" (converged and check passed),
    "models" {response: the round's TwoFidelity}, "kept" (the set's sample, calibrated()["accepted"])}."""
    responses, factors = problem.responses, problem.factors
    lows = low_models(low, replace(problem, seed_sd=seed_sd_low))
    runs = new = high[factors + [r for r in responses]].assign(**{ROUND: 0}).reset_index(drop=True)
    records: list[dict[str, Any]] = []
    while True:
        r, p = len(records), problem.reseeded(sequential.round_seed(problem.seed, len(records)))
        models, cv = high_models(lows, runs, p)
        records.append(_record(r, runs, new, models, cv, p, [x["set"] for x in records]))
        take = min(q, budget - len(runs))
        if records[-1]["done"] or take <= 0 or (afford is not None and not afford(take)):
            return records
        new = _round(r + 1, state, evaluate, lambda: propose(models, runs, p, take, records[-1]["kept"]), responses)
        runs = pd.concat([runs, new], ignore_index=True)
