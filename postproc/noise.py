"""Replicate (seed-to-seed) noise: the noise floor of one response and a pure-error lack-of-fit test.

Replicates are runs at identical factor settings that differ only in their random seed; their spread
is the pure error, the floor below which no meta-model of the response can be expected to fit.
"""
import math

import numpy as np
from scipy import stats


def noise_floor(values):
    """Replicate mean, sample sd (ddof=1; nan for fewer than 2 values) and count n, in the values' units.

    NaN values are dropped. Returns {"mean": float, "sd": float, "n": int}."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[~np.isnan(v)]
    return {"mean": float(v.mean()) if v.size else math.nan,
            "sd": float(v.std(ddof=1)) if v.size > 1 else math.nan,
            "n": int(v.size)}


def lack_of_fit(X, y, y_pred, n_params):
    """Pure-error lack-of-fit F test of a fitted model of y.

    X: (n, d) factor values, replicates are identical rows; y: (n,) observed response; y_pred: (n,)
    the model's predictions at X; n_params: the model's number of fitted coefficients p (intercept
    included). SS_resid = SS_pe + SS_lof, where SS_pe is the spread of y about its replicate-group
    means (df_pe = n - m for m distinct rows) and df_lof = m - p. A small p-value says the model
    misses structure that the replicates show is not noise.

    Returns a dict: n, n_distinct (m), ss_resid, ss_pe, ss_lof (response units^2), df_lof, df_pe,
    F, p, pure_error_sd (sqrt(SS_pe / df_pe), the pooled replicate sd, response units).
    ValueError when there are no replicates (df_pe = 0) or no lack-of-fit df (m <= p)."""
    X = np.asarray(X, dtype=float).reshape(len(y), -1)
    y = np.asarray(y, dtype=float)
    resid = y - np.asarray(y_pred, dtype=float)
    _, group = np.unique(X, axis=0, return_inverse=True)
    group = group.ravel()
    m = int(group.max()) + 1
    df_pe, df_lof = len(y) - m, m - n_params
    if df_pe < 1:
        raise ValueError(f"lack-of-fit needs replicates: {len(y)} runs at {m} distinct settings")
    if df_lof < 1:
        raise ValueError(f"lack-of-fit needs more distinct settings ({m}) than model parameters ({n_params})")
    means = np.bincount(group, weights=y) / np.bincount(group)
    ss_pe = float(np.sum((y - means[group]) ** 2))
    ss_resid = float(np.sum(resid ** 2))
    ss_lof = ss_resid - ss_pe
    F = (ss_lof / df_lof) / (ss_pe / df_pe) if ss_pe > 0 else math.inf
    return {"n": len(y), "n_distinct": m, "ss_resid": ss_resid, "ss_pe": ss_pe, "ss_lof": ss_lof,
            "df_lof": df_lof, "df_pe": df_pe, "F": F, "p": float(stats.f.sf(F, df_lof, df_pe)),
            "pure_error_sd": math.sqrt(ss_pe / df_pe)}
