"""The calibrated set: every parameter set whose predicted responses match the lab within the noise.

A uniform sample of the factor space is kept where, for every response r (e.g. bucket and anchor
angle of repose, deg), |pred_r - lab_r| <= k * sqrt(lab_sd_r^2 + seed_sd_r^2 + pred_sd_r^2):
lab_sd is the lab's spread, seed_sd the simulation's replicate (seed-to-seed) sd and pred_sd the
surrogate's uncertainty of its predicted mean. How much of each factor's range the kept sets span
says whether the lab data pin that factor down.
"""
import numpy as np
import pandas as pd

PINNED, LOOSE = 0.25, 0.75  # interval / bound range below which a factor is pinned / loosely pinned


def verdict(frac):
    """'pinned', 'loosely pinned' or 'not identified' for an interval spanning `frac` of the bound range."""
    return "pinned" if frac < PINNED else "loosely pinned" if frac < LOOSE else "not identified"


def _factor_table(accepted, bounds, empty_verdict):
    """Per factor: lo, hi (2.5 / 97.5 percentiles of the accepted sets), frac of the bound range, verdict, text."""
    rows = []
    for f, (blo, bhi) in bounds.items():
        if accepted.empty:
            rows.append((f, np.nan, np.nan, np.nan, empty_verdict,
                         f"{f}: no sampled parameter set matches the lab targets, so it cannot be calibrated."))
            continue
        lo, hi = np.percentile(accepted[f], [2.5, 97.5])
        frac = (hi - lo) / (bhi - blo)
        said = verdict(frac)
        rows.append((f, lo, hi, frac, said,
                     f"{f} is {said}: 95% of the matching sets lie in [{lo:.3g}, {hi:.3g}], "
                     f"{100 * frac:.0f}% of its range [{blo:.3g}, {bhi:.3g}]."))
    return pd.DataFrame(rows, columns=["factor", "lo", "hi", "frac", "verdict", "text"])


def calibrated_set(models, problem, n=20000):
    """Parameter sets matching every lab target within problem.k combined sd.

    models: {response: surrogate} (e.g. "bucket", "anchor"), each with predict(X, return_std=True)
    giving the mean response and its model sd (postproc.surrogates); problem: core.problem's
    CalibrationProblem (targets {response: (lab mean, lab sd)}, seed_sd {response: replicate sd}, in
    response units; bounds {factor: (lo, hi)}); n uniform points drawn with numpy Generator(problem.seed).

    Returns a dict: accepted (DataFrame of the kept points: the factors, then pred_<r>, sd_<r> and
    z_<r> = (pred - lab) / combined sd per response), factors (DataFrame: factor, lo, hi, frac,
    verdict, text; see _factor_table), n_sampled, acceptance (kept fraction), nearest (dict: the
    sampled point with the smallest largest |z|, its factors, pred_<r> and z_<r>: how far from the lab
    the best the surrogates offer is, which matters most when the set is empty). With no point kept,
    every factor's verdict is "empty: no parameter set matches both targets" (or "... all targets"
    for other than two responses) and lo, hi, frac are nan."""
    targets, seed_sd, bounds = problem.targets, problem.seed_sd, problem.bounds
    missing = sorted((set(models) - set(targets)) | (set(models) - set(seed_sd)))
    if missing:
        raise ValueError(f"no lab target or seed sd for responses {missing}")
    lo, hi = np.array(list(bounds.values()), dtype=float).T
    sample = pd.DataFrame(np.random.default_rng(problem.seed).uniform(lo, hi, size=(n, len(bounds))), columns=list(bounds))
    keep = np.ones(n, dtype=bool)
    for r, model in models.items():
        pred, sd = model.predict(sample, return_std=True)
        lab, lab_sd = targets[r]
        sample[f"pred_{r}"], sample[f"sd_{r}"] = pred, sd
        sample[f"z_{r}"] = (pred - lab) / np.sqrt(lab_sd ** 2 + seed_sd[r] ** 2 + sd ** 2)
        keep &= np.abs(sample[f"z_{r}"].to_numpy()) <= problem.k
    accepted = sample[keep].reset_index(drop=True)
    empty = "empty: no parameter set matches " + ("both targets" if len(models) == 2 else "all targets")
    worst = sample[[f"z_{r}" for r in models]].abs().max(axis=1)
    best = sample.loc[worst.idxmin(), list(bounds) + [f"{p}_{r}" for r in models for p in ("pred", "z")]]
    return {"accepted": accepted, "factors": _factor_table(accepted, bounds, empty),
            "n_sampled": n, "acceptance": float(keep.mean()), "nearest": {k: float(v) for k, v in best.items()}}
