"""Sequential (active-learning) calibration beside the paper's one-shot 27-point Latin hypercube.

Start from a Latin hypercube of n_init runs (doe.design.sample), fit one GP surrogate per response
(postproc.surrogates, family "gp"), run q new points where both responses most probably match the
lab, refit, and repeat until the calibrated set (postproc.calibrated_set) stops changing or the run
budget is spent.

Units: factors in their own units (friction coefficients, -); responses, lab targets and sds in
response units (deg for the angles of repose); distances between points in unit coordinates (each
factor scaled to [0, 1] by its bounds).
"""
import numpy as np
import pandas as pd
from scipy.stats import norm

from doe.design import sample
from postproc import surrogates
from postproc.calibrated_set import calibrated_set

K = 2.0          # target band half-width in combined sd, as calibrated_set's k
RADIUS = 0.15    # batch rule: no two proposed points (nor a proposed and a run point) closer, unit coordinates
N_CANDIDATES = 4000  # uniform candidates scored per proposal
ROUND = "round"  # state column: the round a point was run in (0 = the initial Latin hypercube)


def _unit(X, bounds):
    """X's factors (n, d) scaled to [0, 1] by bounds {factor: (lo, hi)}."""
    lo, hi = np.array(list(bounds.values()), dtype=float).T
    return (X[list(bounds)].to_numpy(dtype=float) - lo) / (hi - lo)


def _models(X, Y, bounds, seed):
    """{response: GP surrogate} of Y {response: (n,)} at X; seed seeds the optimizer restarts."""
    return {r: surrogates.fit("gp", X, np.asarray(y, dtype=float), bounds, seed) for r, y in Y.items()}


def match_probability(models, X, targets, seed_sd, k=K):
    """Probability (n,) that every response's mean at X lies within its lab target band.

    Band of response r: lab_r +- k * s_r, s_r = sqrt(lab_sd_r^2 + seed_sd_r^2) (response units);
    the mean is the GP's posterior of the mean response, N(mu_r, sd_r^2), independent between
    responses: P = prod_r [Phi((lab_r + k s_r - mu_r) / sd_r) - Phi((lab_r - k s_r - mu_r) / sd_r)]."""
    p = np.ones(len(X))
    for r, model in models.items():
        mu, sd = model.predict(X[model.factors], return_std=True)
        lab, lab_sd = targets[r]
        half = k * np.hypot(lab_sd, seed_sd[r])
        sd = np.maximum(sd, 1e-9 * half)  # a zero sd is a step at the band edges
        p *= norm.cdf((lab + half - mu) / sd) - norm.cdf((lab - half - mu) / sd)
    return p


def acquisition(models, X, targets, seed_sd):
    """Score (n,) of running X next: match_probability p."""
    return match_probability(models, X, targets, seed_sd)


def _far(points, others, radius):
    """(n,) True where a point is farther than radius from every one of `others` (unit coordinates)."""
    return np.all(np.linalg.norm(points[:, None, :] - others[None, :, :], axis=2) > radius, axis=1)


def _spread(score, candidates, taken, q, radius):
    """Indices of q candidates picked greedily by descending score, each farther than radius from
    the picked ones and from `taken` (unit coordinates, (n, d) arrays)."""
    free, picked = _far(candidates, taken, radius), []
    for _ in range(q):
        if not free.any():
            raise ValueError(f"no candidate left farther than {radius} from the runs: lower the radius or q")
        picked.append(np.flatnonzero(free)[np.argmax(score[free])])
        free &= _far(candidates, candidates[picked[-1:]], radius)
    return picked


def _propose(models, X, targets, seed_sd, bounds, q, seed, n_candidates=N_CANDIDATES, radius=RADIUS):
    lo, hi = np.array(list(bounds.values()), dtype=float).T
    cand = pd.DataFrame(np.random.default_rng(seed).uniform(lo, hi, (n_candidates, len(bounds))),
                        columns=list(bounds))
    score = acquisition(models, cand, targets, seed_sd)
    picked = _spread(score, _unit(cand, bounds), _unit(X, bounds), q, radius)
    return cand.iloc[picked].reset_index(drop=True)


def propose(X, Y, targets, seed_sd, bounds, q, seed, n_candidates=N_CANDIDATES):
    """q new points (DataFrame, one column per factor of bounds) to run next.

    X: DataFrame of the factor values run so far; Y: {response: (n,) measured values} (e.g.
    "bucket_aor_deg", "anchor_aor_deg"); targets: {response: (lab mean, lab sd)}; seed_sd:
    {response: replicate sd}; bounds: {factor: (lo, hi)}.
    Acquisition: match_probability (k = 2) under GP surrogates fitted to (X, Y), evaluated on
    n_candidates uniform points drawn with numpy Generator(seed); the GPs' optimizer is seeded too.
    Batch: greedy by acquisition, dropping candidates within RADIUS (unit coordinates) of a point
    already picked or already run, so the batch is spread out and no run is repeated."""
    models = _models(X, Y, bounds, seed)
    return _propose(models, X, targets, seed_sd, bounds, q, seed, n_candidates)


def _set_size(models, targets, seed_sd, bounds, seed):
    out = calibrated_set(models, targets, seed_sd, bounds, seed=seed)
    table = out["factors"].set_index("factor")
    return {**{c: table[c].to_dict() for c in ("lo", "hi", "frac")}, "acceptance": out["acceptance"]}


def set_size(X, Y, targets, seed_sd, bounds, seed):
    """Size of the calibrated set predicted by GP surrogates fitted to (X, Y) (arguments as propose).

    Returns {"lo": {factor: lo}, "hi": {factor: hi}, "frac": {factor: (hi - lo) / bound range},
    "acceptance": fraction of calibrated_set's uniform sample (n = 20000, Generator(seed)) kept};
    lo, hi (factor units) are the 2.5 / 97.5 percentiles of the kept sets, nan if none is kept."""
    return _set_size(_models(X, Y, bounds, seed), targets, seed_sd, bounds, seed)


def _change(a, b):
    """Largest relative move of a factor's interval from set a to set b: (|dlo| + |dhi|) / (hi - lo) of a."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return max((abs(b["lo"][f] - a["lo"][f]) + abs(b["hi"][f] - a["hi"][f])) / (a["hi"][f] - a["lo"][f])
                   for f in a["lo"])


def converged(history, rel_tol=0.1, patience=2):
    """Stop rule: True when each of the last `patience` rounds moved the calibrated set by less than rel_tol.

    history: set_size dicts, one per round, oldest first. The move of round t is
    max over factors of (|lo_t - lo_t-1| + |hi_t - hi_t-1|) / (hi_t-1 - lo_t-1), the L1 shift of the
    factor's interval relative to its previous width (so it bounds the relative width change and
    also catches a shift at equal width). Needs patience + 1 sets; an empty set (nan) never converges."""
    if len(history) < patience + 1:
        return False
    moves = [_change(a, b) for a, b in zip(history[-patience - 1:-1], history[-patience:])]
    return bool(all(m < rel_tol for m in moves))  # nan < rel_tol is False


def round_seed(seed, r):
    """Seed (int) of everything random after round r of a run seeded `seed` (GP restarts, samples)."""
    return int(np.random.SeedSequence([seed, r]).generate_state(1)[0])


def _evaluated(evaluate, points, r, responses):
    """points with the response columns of evaluate(points) and the round column."""
    out = evaluate(points)
    return points.assign(**{name: np.asarray(out[name], dtype=float) for name in responses}, **{ROUND: r})


def _state_rounds(state):
    """{round: rows} of a state DataFrame; its rounds must be 0, 1, ... without gaps."""
    if state is None or state.empty:
        return {}
    rounds = sorted(state[ROUND].unique())
    if rounds != list(range(len(rounds))):
        raise ValueError(f"state rounds must be 0..n without gaps, got {rounds}")
    return {int(r): rows.reset_index(drop=True) for r, rows in state.groupby(ROUND)}


def _record(r, runs, new, models, targets, seed_sd, bounds, seed, history):
    """Round record after the runs of round r (see run_rounds)."""
    p = match_probability(models, runs, targets, seed_sd)
    size = _set_size(models, targets, seed_sd, bounds, seed)
    return {"round": r, "points": len(runs), "new": new, "best": runs.iloc[int(np.argmax(p))][list(bounds)].to_dict(),
            "best_match": float(p.max()), "set": size, "converged": converged([*history, size])}


def run_rounds(evaluate, bounds, targets, seed_sd, n_init, q, budget, seed, state=None):
    """Run the sequential calibration; returns one record per round, round 0 the initial design.

    evaluate(points) -> {response: (n,) values} runs a DataFrame of points (factor columns of
    bounds; the study's YADE runners, or a synthetic function in tests). Round 0 is
    doe.design.sample(bounds, n_init, seed); each next round is propose(runs so far, ..., q,
    round_seed(seed, r)) with q cut to the budget (total runs, round 0 included), until converged
    (default rule) or the budget is spent. targets, seed_sd as in propose (their keys name the responses).

    Record: {"round": r, "points": runs so far (int), "new": the round's rows (factor columns,
    response columns, "round"), "best": {factor: value} of the run point with the largest
    match_probability, "best_match": that probability, "set": set_size of the runs so far (per-factor
    lo, hi, frac and acceptance), "converged": bool}. All after round r is seeded by round_seed(seed, r).
    Resuming: state = pd.concat of earlier records' "new" (factor, response and round columns);
    its rounds are taken as run and are neither proposed nor evaluated again, and since each
    proposal depends only on the runs before it and (seed, round), the records equal those of an
    uninterrupted run."""
    done, responses, factors = _state_rounds(state), list(targets), list(bounds)
    new = done.get(0)
    if new is None:
        new = _evaluated(evaluate, sample(bounds, n_init, seed)[factors], 0, responses)
    records, runs = [], new
    while True:
        r, s = len(records), round_seed(seed, len(records))
        models = _models(runs[factors], {name: runs[name] for name in responses}, bounds, s)
        records.append(_record(r, runs, new, models, targets, seed_sd, bounds, s, [x["set"] for x in records]))
        left = budget - len(runs)
        if records[-1]["converged"] or left <= 0:
            return records
        new = done.get(r + 1)
        if new is None:
            points = _propose(models, runs[factors], targets, seed_sd, bounds, min(q, left), s)
            new = _evaluated(evaluate, points, r + 1, responses)
        runs = pd.concat([runs, new], ignore_index=True)
