"""Sequential (active-learning) calibration beside the paper's one-shot 27-point Latin hypercube.

Start from a Latin hypercube of n_init runs (doe.design.sample), fit one GP surrogate per response
(postproc.surrogates, family "gp"), run q new points where the calibrated set's verdict (do both
responses match the lab?) is most probably wrong, refit, and repeat until the calibrated set
(postproc.calibrated_set) stops moving or the run budget is spent.

Units: factors in their own units (friction coefficients, -); responses, lab targets and sds in
response units (deg for the angles of repose); distances between points in unit coordinates (each
factor scaled to [0, 1] by its bounds), weighted by factor relevance for the batch rule (propose).
"""
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.stats import norm

from core.problem import CalibrationProblem
from doe.design import sample
from postproc import surrogates
from postproc.calibrated_set import calibrated_set

RADIUS = 0.15        # batch rule: least distance of a proposed point to the others and to the runs (see propose)
Models = Mapping[str, Any]              # {response: surrogate with predict(X, return_std=True)}
Responses = Mapping[str, Any]           # {response: (n,) values}
N_CANDIDATES = 4000  # uniform candidates scored per proposal
ROUND = "round"      # state column: the round a point was run in (0 = the initial Latin hypercube)


def _unit(X: pd.DataFrame, bounds: Mapping[str, tuple[float, float]]) -> np.ndarray:
    """X's factors (n, d) scaled to [0, 1] by bounds {factor: (lo, hi)}."""
    lo, hi = np.array(list(bounds.values()), dtype=float).T
    return (X[list(bounds)].to_numpy(dtype=float) - lo) / (hi - lo)


def fit_models(X: pd.DataFrame, Y: Responses, problem: CalibrationProblem) -> dict[str, Any]:
    """{response: GP surrogate} of Y {response: (n,)} at X; problem.seed seeds the optimizer restarts; each
    GP's white noise starts at the response's problem.seed_sd and may not fall below half of it
    (postproc.surrogates.NOISE_FLOOR): with ~10 runs a free GP interpolates the seed noise and
    pins the calibrated set to it (synthetic study, tests/test_sequential.py); inputs warped by problem.warp."""
    return {r: surrogates.fit("gp", X, np.asarray(y, dtype=float), problem.bounds, problem.seed,
                              noise_sd=problem.seed_sd[r], warp=problem.warp) for r, y in Y.items()}


def _bands(models: Models, X: pd.DataFrame,
           problem: CalibrationProblem) -> Iterator[tuple[np.ndarray, np.ndarray, float, float]]:
    """Per response: (GP mean (n,), its sd (n,), lab mean, s) with s = sqrt(lab_sd^2 + seed_sd^2)."""
    for r, model in models.items():
        mu, sd = model.predict(X[model.factors], return_std=True)
        lab, lab_sd = problem.targets[r]
        yield mu, sd, lab, np.hypot(lab_sd, problem.seed_sd[r])


def match_probability(models: Models, X: pd.DataFrame, problem: CalibrationProblem) -> np.ndarray:
    """Probability p (n,) that every response's mean at X lies within its lab target band.

    Band of response r: lab_r +- k s_r (k = problem.k), s_r = sqrt(lab_sd_r^2 + seed_sd_r^2) (response units), the
    true calibrated set's band; the mean response is the GP posterior N(mu_r, sd_r^2), independent
    between responses: p = prod_r [Phi((lab_r + k s_r - mu_r) / sd_r) - Phi((lab_r - k s_r - mu_r) / sd_r)]."""
    p, k = np.ones(len(X)), problem.k
    for mu, sd, lab, s in _bands(models, X, problem):
        sd = np.maximum(sd, 1e-9 * s)  # a zero sd makes p a step at the band edges
        p *= norm.cdf((lab + k * s - mu) / sd) - norm.cdf((lab - k * s - mu) / sd)
    return p


def z_max(models: Models, X: pd.DataFrame, problem: CalibrationProblem) -> np.ndarray:
    """(n,) largest |z_r| over the responses, z_r = (mu_r - lab_r) / sqrt(s_r^2 + sd_r^2) as in
    calibrated_set (restated for given points: calibrated_set draws its own), which keeps X where
    z_max <= k; the smallest z_max is the best match."""
    return np.max([np.abs(mu - lab) / np.hypot(s, sd) for mu, sd, lab, s in _bands(models, X, problem)], axis=0)


def acquisition(models: Models, X: pd.DataFrame, problem: CalibrationProblem) -> np.ndarray:
    """Probability (n,) that the calibrated set's verdict at X is wrong: 1 - p where calibrated_set
    keeps X, p where it drops it (p = match_probability, the GPs' belief that X is in the true set).

    Its mean over the box is the expected misclassified volume of the calibrated set, the error
    of a level-set estimate (Bect et al. 2012); running the point of largest error is the
    level-set ("straddle", Bryan et al. 2005) rule with the set's own verdict: it goes to the boundary as far as the surrogates know it
    (p near 1/2) and to places the set keeps only because the surrogates are unsure there (large
    sd widens calibrated_set's tolerance), which is what inflates the per-factor intervals."""
    p = match_probability(models, X, problem)
    return np.where(z_max(models, X, problem) <= problem.k, 1.0 - p, p)


def _far(points: np.ndarray, others: np.ndarray, radius: float) -> np.ndarray:
    """(n,) True where a point is farther than radius from every one of `others` ((m, d), same coordinates)."""
    return np.all(np.linalg.norm(points[:, None, :] - others[None, :, :], axis=2) > radius, axis=1)


def _spread(score: np.ndarray, candidates: np.ndarray, taken: np.ndarray, q: int, radius: float) -> list[int]:
    """Indices of q candidates picked greedily by descending score, each farther than radius from
    the picked ones and from `taken` (candidates (n, d), taken (m, d), same coordinates); where the
    box has no room for q such points (few relevant factors shrink the weighted distances), the
    radius is halved until it has (at most 6 times, then ValueError)."""
    picked: list[int]
    for r in radius * 0.5 ** np.arange(7):
        free, picked = _far(candidates, taken, r), []
        while len(picked) < q and free.any():
            picked.append(np.flatnonzero(free)[np.argmax(score[free])])
            free &= _far(candidates, candidates[picked[-1:]], r)
        if len(picked) == q:
            return picked
    raise ValueError(f"no room for {q} candidates farther than {r:.4f} from the runs and each other")


def _relevance(models: Models, X: pd.DataFrame, bounds: Mapping[str, tuple[float, float]],
               step: float = 0.01) -> np.ndarray:
    """(d,) weight of each factor in batch distances: max over responses of the mean |slope| of the
    GP mean along the factor at the points X (the runs; unit coordinates, forward differences of
    `step` of the bound range), relative to that response's steepest factor: 1 for a response's
    most active factor, ~0 for a factor no response depends on."""
    lo, hi = np.array(list(bounds.values()), dtype=float).T
    weights = []
    for m in models.values():
        base = m.predict(X)
        slope = np.array([np.mean(np.abs(m.predict(X.assign(**{f: X[f] + step * (b - a)})) - base)) / step
                          for f, a, b in zip(bounds, lo, hi)])
        weights.append(slope / max(slope.max(), 1e-12))
    return np.max(weights, axis=0)


def _propose(models: Models, X: pd.DataFrame, problem: CalibrationProblem, q: int,
             n_candidates: int = N_CANDIDATES) -> pd.DataFrame:
    bounds = problem.bounds
    lo, hi = np.array(list(bounds.values()), dtype=float).T
    cand = pd.DataFrame(np.random.default_rng(problem.seed).uniform(lo, hi, (n_candidates, len(bounds))),
                        columns=list(bounds))
    w = _relevance(models, X, bounds)
    picked = _spread(acquisition(models, cand, problem), _unit(cand, bounds) * w, _unit(X, bounds) * w, q, RADIUS)
    return cand.iloc[picked].reset_index(drop=True)


def propose(X: pd.DataFrame, Y: Responses, problem: CalibrationProblem, q: int,
            n_candidates: int = N_CANDIDATES) -> pd.DataFrame:
    """q new points (DataFrame, one column per factor of problem.bounds, factor units) to run next.

    X: DataFrame of the factor values run so far; Y: {response: (n,) measured values} (e.g.
    "bucket_aor_deg", "anchor_aor_deg"); problem: core.problem.CalibrationProblem (targets, seed_sd
    and bounds; its responses are Y's).
    Acquisition: the probability that calibrated_set's verdict is wrong (see acquisition; k = problem.k)
    under GP surrogates fitted to (X, Y), on n_candidates uniform points of numpy Generator(problem.seed)
    (which also seeds the GP restarts).
    Batch: greedy by acquisition, each pick dropping the candidates within RADIUS of it; candidates
    within RADIUS of a run point are dropped first, so no run is repeated (RADIUS halved where the
    box has no room: _spread). Distances are in unit
    coordinates weighted by factor relevance (_relevance), so a batch does not spread along a
    factor the responses ignore (an inert ca_roll) instead of the active ones."""
    return _propose(fit_models(X, Y, problem), X, problem, q, n_candidates)


def models_set_size(models: Models, problem: CalibrationProblem) -> dict[str, Any]:
    """set_size of given surrogates `models` {response: fitted surrogate} (e.g. fit_models' with a
    discrepancy_sd added)."""
    return size_of(calibrated_set(models, problem))


def size_of(out: dict[str, Any]) -> dict[str, Any]:
    """set_size's dict of a calibrated_set result."""
    table = out["factors"].set_index("factor")
    return {**{c: table[c].to_dict() for c in ("lo", "hi", "frac")}, "acceptance": out["acceptance"]}


def set_size(X: pd.DataFrame, Y: Responses, problem: CalibrationProblem) -> dict[str, Any]:
    """Size of the calibrated set predicted by GP surrogates fitted to (X, Y) (arguments as propose).

    Returns {"lo": {factor: lo}, "hi": {factor: hi}, "frac": {factor: (hi - lo) / bound range},
    "acceptance": kept fraction of calibrated_set's 20000 uniform points (Generator(problem.seed))};
    lo, hi (factor units) are the 2.5 / 97.5 percentiles of the kept sets, nan if none is kept."""
    return models_set_size(fit_models(X, Y, problem), problem)


def set_points(X: pd.DataFrame, Y: Responses, problem: CalibrationProblem) -> pd.DataFrame:
    """calibrated_set's kept sample behind set_size (same arguments, same GPs and sample): a DataFrame
    uniform over the calibrated set, columns the factors (factor units), pred_<r>, sd_<r>, z_<r>."""
    return calibrated_set(fit_models(X, Y, problem), problem)["accepted"]


def _move(a: Mapping[str, Any], b: Mapping[str, Any]) -> float:
    """Largest move of a factor's interval from set a to set b: (|dlo| + |dhi|) / (hi - lo of a)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return max((abs(b["lo"][f] - a["lo"][f]) + abs(b["hi"][f] - a["hi"][f])) / (a["hi"][f] - a["lo"][f])
                   for f in a["lo"])


def converged(history: Sequence[dict[str, Any]], rel_tol: float = 0.1, patience: int = 2) -> bool:
    """Stop rule: True when each of the last `patience` rounds moved the calibrated set by less than rel_tol.

    history: set_size dicts, one per round, oldest first. The move of round t is
    max over factors of (|lo_t - lo_t-1| + |hi_t - hi_t-1|) / (hi_t-1 - lo_t-1): each factor's
    interval shift relative to its previous width, which bounds the relative width change and also
    catches a shift at equal width. Needs patience + 1 sets; a move from or to an empty set (nan)
    or a zero width is never below rel_tol."""
    if len(history) < patience + 1:
        return False
    return all(_move(a, b) < rel_tol for a, b in zip(history[-patience - 1:-1], history[-patience:]))


def round_seed(seed: int, r: int) -> int:
    """Seed (int) of everything random after round r of a run seeded `seed` (GP restarts, samples)."""
    return int(np.random.SeedSequence([seed, r]).generate_state(1)[0])


def _state_rounds(state: pd.DataFrame | None) -> dict[int, pd.DataFrame]:
    """{round: rows} of a state DataFrame; its rounds must be 0, 1, ... without gaps."""
    if state is None or state.empty:
        return {}
    rounds = sorted(int(r) for r in state[ROUND].unique())
    if rounds != list(range(len(rounds))):
        raise ValueError(f"state rounds must be 0..n without gaps, got {rounds}")
    return {int(r): rows.reset_index(drop=True) for r, rows in state.groupby(ROUND)}


def _round(r: int, done: Mapping[int, pd.DataFrame], evaluate: Callable[[pd.DataFrame], Responses],
           points: Callable[[], pd.DataFrame], responses: Sequence[str]) -> pd.DataFrame:
    """Rows of round r: from the state `done` if there, else points() (factor DataFrame) evaluated."""
    if r in done:
        return done[r]
    pts = points()
    out = evaluate(pts)
    return pts.assign(**{name: np.asarray(out[name], dtype=float) for name in responses}, **{ROUND: r})


def _record(r: int, runs: pd.DataFrame, new: pd.DataFrame, models: Models, problem: CalibrationProblem,
            history: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Round record after the runs of round r (see run_rounds; problem seeded for the round)."""
    z = z_max(models, runs, problem)
    best = runs.iloc[[int(np.argmin(z))]]
    size = models_set_size(models, problem)
    return {"round": r, "points": len(runs), "new": new, "best": best[problem.factors].iloc[0].to_dict(),
            "best_z": float(z.min()), "best_match": float(match_probability(models, best, problem)[0]),
            "set": size, "converged": converged([*history, size])}


def run_rounds(evaluate: Callable[[pd.DataFrame], Responses], problem: CalibrationProblem, n_init: int, q: int,
               budget: int, state: pd.DataFrame | None = None) -> list[dict[str, Any]]:
    """Run the sequential calibration; returns one record per round, round 0 the initial design.

    evaluate(points) -> {response: (n,) values} runs a DataFrame of points (factor columns of
    problem.bounds; the study's YADE runners, or a synthetic function in tests). Round 0 is
    doe.design.sample(bounds, n_init, problem.seed); round r + 1 is propose(runs of rounds 0..r, problem
    reseeded round_seed(seed, r), min(q, budget left)); it stops after the round that converged (default
    rule) or spent the budget (total runs, round 0 included). problem as in propose, its targets name
    the responses.

    Record: {"round": r, "points": runs so far, "new": the round's rows (factor columns, response
    columns, "round"), "best": {factor: value} of the best-matching run point (smallest z_max),
    "best_z": its z_max, "best_match": its match_probability, "set": set_size of the runs so far
    (per-factor lo, hi, frac; acceptance), "converged": bool}; everything random after round r is
    seeded by round_seed(problem.seed, r).
    Resuming: state = pd.concat of earlier records' "new"; its rounds count as run and are neither
    proposed nor evaluated again. A proposal depends only on the runs before it and on
    (seed, round), so a resumed run gives the records of an uninterrupted one."""
    done, responses, factors = _state_rounds(state), problem.responses, problem.factors
    runs = new = _round(0, done, evaluate, lambda: sample(problem.bounds, n_init, problem.seed)[factors], responses)
    records: list[dict[str, Any]] = []
    while True:
        r, p = len(records), problem.reseeded(round_seed(problem.seed, len(records)))
        models = fit_models(runs[factors], {name: runs[name] for name in responses}, p)
        records.append(_record(r, runs, new, models, p, [x["set"] for x in records]))
        left = budget - len(runs)
        if records[-1]["converged"] or left <= 0:
            return records
        new = _round(r + 1, done, evaluate, lambda: _propose(models, runs[factors], p, min(q, left)), responses)
        runs = pd.concat([runs, new], ignore_index=True)
