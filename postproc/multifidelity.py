"""Two-fidelity surrogate of one response: Kennedy and O'Hagan's autoregressive form
high(x) = rho * low(x) + delta(x) (Kennedy and O'Hagan 2000; Le Gratiet's recursive fit).

low is a Surrogate fitted on the low-fidelity runs (the reduced rigs; postproc.surrogates, "gp");
rho and delta are fitted on the high-fidelity runs (the full-size rigs) against the low model's mean
there, in one of the FORMS, chosen by leave-one-out cross-validation on the high runs (choose: the
simplest form whose LOO mean squared error is within one standard error of the least, Breiman's
one-standard-error rule, as ~10 folds estimate an MSE only to ~1/3 of itself):
  "shift"     rho = 1, delta = c                       (1 coefficient: the scale bridge of rig-check)
  "constant"  rho, delta = c                           (2, OLS on [low mean, 1])
  "linear"    rho, delta = c + b . x                   (2 + d, x scaled to [-1, 1] by the bounds)
  "gp"        rho of "constant", delta a GP (postproc.surrogates "gp") on y - rho * low mean
Units: responses in response units (deg); factors in their own units.
Predicted sd of the mean: the form's own (OLS: D cov D'; GP: its posterior sd of the mean) and the
low model's sd at x scaled by rho, in quadrature. The OLS residual variance may not fall below
(NOISE_FLOOR * noise_sd)^2 (noise_sd: the high fidelity's seed sd), as the GP's white noise.
"""
import math

import numpy as np
import pandas as pd

from postproc.surrogates import NOISE_FLOOR, GPSurrogate, Surrogate

FORMS = ("shift", "constant", "linear", "gp")   # simplest first: the CV tie rule picks the first


def min_runs(form, d):
    """Fewest high runs leave-one-out can test `form` on (every fold keeps a residual degree of
    freedom; the GP as many as the linear form, whose trend it generalizes); d = number of factors."""
    return {"shift": 2, "constant": 4, "linear": d + 4, "gp": d + 4}[form]


class TwoFidelity(Surrogate):
    """high = rho * low + delta fitted to y (n,) at X (factor DataFrame) for one form (module doc)."""

    def __init__(self, low, form, X, y, noise_sd=None, seed=0, kernel=None):
        super().__init__(low.bounds)
        if form not in FORMS:
            raise ValueError(f"unknown two-fidelity form {form!r}; choose from {list(FORMS)}")
        self.low, self.form, self.family = low, form, f"ar1-{form}"
        X, y = self._frame(X)[self.factors].reset_index(drop=True), np.asarray(y, dtype=float)
        self.floor = (NOISE_FLOOR * noise_sd) ** 2 if noise_sd else 0.0
        self.fallback = noise_sd ** 2 if noise_sd else 0.0
        m = low.predict(X)
        if form == "gp":
            self.rho = TwoFidelity(low, "constant", X, y, noise_sd, seed).rho
            self.delta = GPSurrogate(self.bounds, X, y - self.rho * m, seed, noise_sd, kernel)
            return
        D = self._design(X, m)
        target = y - m if form == "shift" else y
        self.beta, *_ = np.linalg.lstsq(D, target, rcond=None)
        dof = len(y) - D.shape[1]
        rss = float(np.sum((target - D @ self.beta) ** 2))
        scale = max(rss / dof, self.floor) if dof > 0 else self.fallback
        self.cov = scale * np.linalg.pinv(D.T @ D)
        self.noise_var = scale
        self.rho = 1.0 if form == "shift" else float(self.beta[0])

    def _design(self, X, m):
        ones = np.ones((len(X), 1))
        if self.form == "shift":
            return ones
        if self.form == "constant":
            return np.column_stack([m, ones])
        lo, hi = np.array([self.bounds[f] for f in self.factors], dtype=float).T
        coded = 2.0 * (X[self.factors].to_numpy(dtype=float) - lo) / (hi - lo) - 1.0
        return np.column_stack([m, ones, coded])

    def _moments(self, X, return_std):
        """(mean, variance of the mean or None, one run's noise variance) at X."""
        m, s = self.low.predict(X, return_std=True)
        low_var = (self.rho * s) ** 2
        if self.form == "gp":
            mean, sd = self.delta.predict(X, return_std=True)
            return self.rho * m + mean, sd ** 2 + low_var, self.delta.noise_sd ** 2
        D = self._design(X, m)
        mean = D @ self.beta + (m if self.form == "shift" else 0.0)
        return mean, np.einsum("ij,jk,ik->i", D, self.cov, D) + low_var, self.noise_var


def loo(low, form, X, y, noise_sd=None, seed=0, full=None):
    """Leave-one-out (error y - mean, sd of the mean), each (n,), of `form` on the high runs; the GP
    form's folds refit its hyperparameters from those of `full` (the form fitted to all runs; fitted
    here if None) without random restarts, 3x fewer optimizer runs than a fresh fit."""
    X, y = X.reset_index(drop=True), np.asarray(y, dtype=float)
    if form == "gp" and full is None:
        full = TwoFidelity(low, form, X, y, noise_sd, seed)
    kernel = full.delta.gp.kernel_ if form == "gp" else None
    err, sd = np.empty(len(y)), np.empty(len(y))
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        model = TwoFidelity(low, form, X[keep], y[keep], noise_sd, seed, kernel)
        mean, sd[i:i + 1] = model.predict(X.iloc[[i]], return_std=True)
        err[i] = y[i] - mean[0]
    return err, sd


def _choose(low, X, y, noise_sd, seed, forms):
    """(choose's table, {form: the form fitted to all runs})."""
    if len(y) == 0:
        raise ValueError("no high-fidelity runs: the two-fidelity model needs at least one")
    X = X.reset_index(drop=True)
    rows, full = [], {}
    for form in forms:
        if len(y) < min_runs(form, len(low.factors)):
            continue
        full[form] = TwoFidelity(low, form, X, y, noise_sd, seed)
        err, sd = loo(low, form, X, y, noise_sd, seed, full[form])
        z = err / np.sqrt(sd ** 2 + (noise_sd or 0.0) ** 2)
        rows.append((form, math.sqrt(np.mean(err ** 2)), float(np.std(err ** 2, ddof=1) / math.sqrt(len(y))),
                     math.sqrt(np.mean(z ** 2))))
    columns = ["form", "loo_rmse", "loo_mse_se", "loo_z_rms"]
    if not rows:
        full["shift"] = TwoFidelity(low, "shift", X, y, noise_sd, seed)
        return pd.DataFrame([("shift", *[math.nan] * 3)], columns=columns).assign(best=True), full
    table = pd.DataFrame(rows, columns=columns)
    least = table["loo_rmse"].idxmin()
    ok = table["loo_rmse"] ** 2 <= table["loo_rmse"][least] ** 2 + table["loo_mse_se"][least]
    table["best"] = ok & (ok.cumsum() == 1)
    return table, full


def choose(low, X, y, noise_sd=None, seed=0, forms=FORMS):
    """Each form that len(y) high runs can test, leave-one-out; DataFrame form, loo_rmse, loo_mse_se
    (standard error of the LOO mean squared error), loo_z_rms (z = error / sqrt(sd^2 + noise_sd^2): 1
    for an sd that is right), best (the first form, simplest first, whose MSE is within one standard
    error of the least). With fewer runs than any form needs, "shift" untested (nan columns); no
    runs: ValueError."""
    return _choose(low, X, y, noise_sd, seed, forms)[0]


def fit(low, X, y, noise_sd=None, seed=0, forms=FORMS):
    """(TwoFidelity of the form choose() picks, choose's table) for high runs y (n,) at X."""
    table, full = _choose(low, X, y, noise_sd, seed, forms)
    return full[table.loc[table["best"], "form"].iloc[0]], table
