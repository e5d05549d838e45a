"""Derringer-Suich desirability: joint minimisation of several meta-model responses (JMP profiler).

Each response y (e.g. an AOR mean square error, deg^2) gets a desirability d in [0, 1] (1 = at or
below its `low` target, 0 = at or above `high`); the overall desirability D is their geometric mean.
"""
import numpy as np
import pandas as pd


def d_minimize(y, low, high, s=1.0):
    """Desirability of a response to minimise: 1 for y <= low, 0 for y >= high,
    ((high - y) / (high - low))**s between (s > 0 shapes the curve). low == high gives a step."""
    if high < low:
        raise ValueError(f"desirability needs low <= high, got low={low}, high={high}")
    y = np.asarray(y, dtype=float)
    if high == low:
        return (y <= low).astype(float)
    return np.clip((high - y) / (high - low), 0.0, 1.0) ** s


def overall(ds):
    """Overall desirability D: geometric mean over a list of equal-length desirability arrays."""
    ds = np.asarray(ds, dtype=float)
    return np.prod(ds, axis=0) ** (1.0 / len(ds))


def _evaluate(models, points, targets):
    """points plus pred_<response> (clipped >= 0), d_<response> and D columns; and the (low, high) used.

    targets: {response: (low, high)}; a response without one uses min/max of its predictions."""
    responses = [m.response for m in models]
    if len(set(responses)) != len(responses):
        raise ValueError(f"models must have distinct responses, got {responses}")
    targets = targets or {}
    unknown = sorted(set(targets) - set(responses))
    if unknown:
        raise ValueError(f"targets given for unknown responses {unknown}; models have {responses}")
    table, limits = points.copy(), {}
    for m in models:
        pred = np.clip(m.predict(points), 0.0, None)
        limits[m.response] = tuple(float(v) for v in targets.get(m.response, (pred.min(), pred.max())))
        table[f"pred_{m.response}"] = pred
        table[f"d_{m.response}"] = d_minimize(pred, *limits[m.response])
    table["D"] = overall([table[f"d_{r}"] for r in responses])
    return table, limits


def optimize(models, bounds, n=5000, seed=7, targets=None):
    """Best of n uniform random points in bounds ({factor: (lo, hi)}) for joint minimisation.

    Returns a dict: best {factor: value}, best_predictions {response: value}, best_desirability (D),
    targets {response: (low, high)} used, and samples (DataFrame of the points with pred_*, d_*, D).
    Points tied at the highest D (a plateau where a prediction is clipped at 0 or a model is flat)
    are ranked by the sum of their unclipped predictions, each scaled by its (low, high) range.
    A factor that no model uses has no effect on D: it is set to the centre of its bounds (where
    JMP's profiler leaves it) and listed in free_factors."""
    lo, hi = np.array(list(bounds.values()), dtype=float).T
    points = pd.DataFrame(np.random.default_rng(seed).uniform(lo, hi, size=(n, len(bounds))), columns=list(bounds))
    samples, limits = _evaluate(models, points, targets)
    D = samples["D"].to_numpy()
    tied = np.flatnonzero(D >= D.max() - 1e-12)
    rank = sum((m.predict(samples.iloc[tied]) - limits[m.response][0]) / (limits[m.response][1] - limits[m.response][0])
               for m in models if limits[m.response][1] > limits[m.response][0])
    row = samples.iloc[int(tied[np.argmin(rank)]) if np.ndim(rank) else int(tied[0])]
    used = {f for m in models for t in m.terms for f in t.split(":")}
    free = [f for f in bounds if f not in used]
    return {"best": {f: float(row[f]) if f in used else 0.5 * (bounds[f][0] + bounds[f][1]) for f in bounds},
            "free_factors": free,
            "best_predictions": {m.response: float(row[f"pred_{m.response}"]) for m in models},
            "best_desirability": float(row["D"]),
            "targets": limits,
            "samples": samples}


def profiles(models, best, bounds, n=51, targets=None):
    """Prediction profiles (JMP profiler): per factor, its n-point grid over bounds plus best[factor]
    (n + 1 sorted rows), the other factors held at best; returns {factor: DataFrame of the factor
    values, pred_*, d_* and D}. Pass optimize()['targets'] so D matches the optimum; default limits
    are min/max of each response over all profiles together."""
    grids = {}
    for f, (lo, hi) in bounds.items():
        grid = np.sort(np.append(np.linspace(lo, hi, n), best[f]))
        grids[f] = pd.DataFrame({g: grid if g == f else np.full(grid.size, float(best[g])) for g in bounds})
    table, _ = _evaluate(models, pd.concat(grids), targets)
    return {f: table.loc[f].reset_index(drop=True) for f in bounds}
