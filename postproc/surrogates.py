"""Surrogate models of one DOE response behind one interface, compared by k-fold cross-validation.

fit(family, X, y, bounds) returns a Surrogate: `family`, `factors`, `bounds` and
predict(X, return_std=False, noise=False) -> mean, or (mean, sd), in response units.
X: a DataFrame with one column per factor, or a 2-D array with the factors in bounds order.
bounds: {factor: (lo, hi)} (default: the data range); they code the inputs, so CV folds share them.
sd: with noise=False the sd of the predicted mean response (model uncertainty, and the model's
discrepancy_sd added in quadrature); with noise=True that of one new run (adds the fitted residual /
white-noise variance).

Cross-validation also checks that sd (compare): z = out-of-fold error / sqrt(sd^2 + noise_sd^2)
should have an rms of 1 and 95 % of |z| within 2. A model fitted to ~10 runs is often surer of
itself than its errors on runs it has not seen (a smooth model misses a steep change, a GP's
fitted length scales are taken as known); discrepancy_sd is the sd delta >= 0 which, added in
quadrature, makes the rms 1 (fit(..., discrepancy_sd=delta) applies it): the model discrepancy
of calibration practice (Kennedy and O'Hagan 2001), here measured by cross-validation.

Families:
  "stepwise"  postproc.stepwise term selection (main effects, two-way interactions), then OLS;
  "quadratic" OLS on all main effects, squares and two-way interactions (1 + 2d + d(d-1)/2 terms);
  "gp"        Gaussian process, ConstantKernel * RBF(one length scale per factor) + WhiteKernel,
              on inputs scaled to [0, 1] by the bounds (then warped u -> u ** warp where fit is given
              a warp below 1: it stretches each factor's low end and squeezes its high end, as an
              angle of repose steep at low friction and saturating at high wants) and a standardized
              y. Given the response's
              replicate sd (noise_sd), the white noise starts there and may not fall below half of
              it (NOISE_FLOOR): with ~10 runs a free GP otherwise interpolates the seed noise.
"""
import math
import warnings

import numpy as np
import pandas as pd
from scipy.optimize import brentq
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.model_selection import KFold

from postproc.stepwise import _bounds, _code, _columns, _design, _ols, candidate_terms, fit_stepwise

_Y = "__response__"  # column name of y handed to fit_stepwise
NOISE_FLOOR = 0.5    # lowest GP white-noise sd, as a fraction of the replicate sd handed to fit()


class Surrogate:
    """Base: a fitted model of one response over named, bounded factors."""
    family = None
    discrepancy_sd = 0.0  # added in quadrature to the sd of the mean, response units (compare's discrepancy_sd)

    def __init__(self, bounds):
        self.bounds = bounds
        self.factors = list(bounds)

    def _frame(self, X):
        if isinstance(X, pd.DataFrame):
            return X
        return pd.DataFrame(np.asarray(X, dtype=float).reshape(-1, len(self.factors)), columns=self.factors)

    def predict(self, X, return_std=False, noise=False):
        """Predicted mean response (n,) at X; with return_std, (mean, sd), sd (n,) of the mean
        (noise=False) or of one new run (noise=True); response units."""
        mean, var, noise_var = self._moments(self._frame(X), return_std)
        if not return_std:
            return mean
        var = np.clip(var, 0.0, None) + self.discrepancy_sd ** 2 + (noise_var if noise else 0.0)
        return mean, np.sqrt(var)


class LinearSurrogate(Surrogate):
    """OLS on stepwise-style terms ("a", "a:b", "a:a") of the factors coded to [-1, 1] by the bounds."""

    def __init__(self, family, bounds, terms, X, y):
        super().__init__(bounds)
        self.family, self.terms = family, list(terms)
        self.result = _ols(self._coded(X), y, self.terms)
        if self.result is None:
            raise ValueError(f"{family}: {len(y)} runs cannot fit {1 + len(self.terms)} coefficients")

    def _coded(self, X):
        return _code(_columns(X, self.factors), self.bounds)

    def _moments(self, X, return_std):
        """(mean, variance of the mean or None, residual variance) at X."""
        D = _design(self._coded(X), self.terms)
        if not return_std:
            return D @ self.result.params, None, None
        var = np.einsum("ij,jk,ik->i", D, self.result.cov_params(), D)
        return D @ self.result.params, var, self.result.scale


class GPSurrogate(Surrogate):
    """Gaussian process on [0, 1]-scaled inputs and standardized y (float array); seed seeds the
    2 random restarts of the kernel hyperparameter optimizer; noise_sd (response units, or None):
    the replicate sd that sets the white-noise start and floor (module docstring); kernel: a fitted
    kernel (another GPSurrogate's gp.kernel_) to start the optimizer from, without restarts (fast
    refits of a subset, e.g. CV folds); warp: inputs seen as u ** warp (module docstring)."""
    family = "gp"

    def __init__(self, bounds, X, y, seed=0, noise_sd=None, kernel=None, warp=1.0):
        super().__init__(bounds)
        self.warp = float(warp)
        self.y_mean, self.y_sd = float(np.mean(y)), float(np.std(y)) or 1.0
        known = noise_sd is not None and np.isfinite(noise_sd) and noise_sd > 0
        level, lo = ((noise_sd / self.y_sd) ** 2, (NOISE_FLOOR * noise_sd / self.y_sd) ** 2) if known else (0.1, 1e-6)
        # in standardized y: a replicate sd above the data's own starts at 1 (all noise), the floor at most 0.5
        fresh = (ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.full(len(self.factors), 0.5), (1e-2, 1e2))
                 + WhiteKernel(min(level, 1.0), (min(lo, 0.5), 1e1)))
        self.gp = (GaussianProcessRegressor(fresh, n_restarts_optimizer=2, random_state=seed) if kernel is None
                   else GaussianProcessRegressor(kernel, random_state=seed))
        with warnings.catch_warnings():  # a length scale at its upper bound just means an inert factor
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.gp.fit(self._unit(X), (y - self.y_mean) / self.y_sd)

    @property
    def noise_sd(self):
        """Fitted white-noise sd, response units."""
        return math.sqrt(self.gp.kernel_.k2.noise_level) * self.y_sd

    def _unit(self, X):
        """X's factors scaled to [0, 1] by the bounds, as u ** warp (a value below its lower bound counts as at it)."""
        lo, hi = np.array([self.bounds[f] for f in self.factors]).T
        u = (X[self.factors].to_numpy(dtype=float) - lo) / (hi - lo)
        return u if self.warp == 1.0 else np.clip(u, 0.0, None) ** self.warp

    def _moments(self, X, return_std):
        """(mean, variance of the mean or None, white-noise variance) at X."""
        if not return_std:
            return self.gp.predict(self._unit(X)) * self.y_sd + self.y_mean, None, None
        mean, sd = self.gp.predict(self._unit(X), return_std=True)  # sd includes the white noise
        return mean * self.y_sd + self.y_mean, sd ** 2 * self.y_sd ** 2 - self.noise_sd ** 2, self.noise_sd ** 2


def _stepwise(bounds, X, y, seed, noise_sd=None):
    model = fit_stepwise({**_columns(X, bounds), _Y: y}, _Y, list(bounds), bounds, cv_folds=None)
    return LinearSurrogate("stepwise", bounds, model.terms, X, y)


def _quadratic(bounds, X, y, seed, noise_sd=None):
    return LinearSurrogate("quadratic", bounds, candidate_terms(bounds) + [f"{f}:{f}" for f in bounds], X, y)


FAMILIES = {"stepwise": _stepwise, "quadratic": _quadratic, "gp": GPSurrogate}


def _inputs(X, y, bounds):
    """(X as a DataFrame of the factors, y as floats, validated bounds)."""
    if not isinstance(X, pd.DataFrame):
        X = np.asarray(X, dtype=float)
        X = pd.DataFrame(X, columns=list(bounds) if bounds else [f"x{i}" for i in range(X.shape[1])])
    factors = list(bounds) if bounds else list(X.columns)
    bounds = _bounds(_columns(X, factors), bounds)
    y = np.asarray(y, dtype=float)
    if y.shape != (len(X),):
        raise ValueError(f"y must have one value per row of X ({len(X)}), got shape {y.shape}")
    return X[factors].reset_index(drop=True), y, bounds


def fit(family, X, y, bounds=None, seed=0, noise_sd=None, discrepancy_sd=0.0, warp=1.0):
    """Fit one surrogate family (a FAMILIES key) to y (n,) at X (n, d); returns a Surrogate.

    seed: seeds the GP optimizer restarts (the OLS families are deterministic); noise_sd: the
    response's replicate sd (response units), the GP's white-noise floor (module docstring);
    discrepancy_sd: added in quadrature to the predicted sd of the mean (compare's discrepancy_sd);
    warp: the GP's input warp exponent (1 = none; the OLS families take none)."""
    if family not in FAMILIES:
        raise ValueError(f"unknown surrogate family {family!r}; choose from {list(FAMILIES)}")
    X, y, bounds = _inputs(X, y, bounds)
    extra = {"warp": warp} if family == "gp" else {}
    model = FAMILIES[family](bounds, X, y, seed, noise_sd, **extra)
    model.discrepancy_sd = float(discrepancy_sd)
    return model


def cv_predictions(family, X, y, k=5, seed=0, bounds=None, noise_sd=None):
    """Out-of-fold (error y - mean, sd of the mean), each (n,), response units, of k-fold CV.

    Folds: sklearn KFold(k, shuffle=True, random_state=seed); bounds default to the full data range."""
    X, y, bounds = _inputs(X, y, bounds)
    err, sd = np.empty(len(y)), np.empty(len(y))
    for train, test in KFold(k, shuffle=True, random_state=seed).split(X):
        model = fit(family, X.iloc[train], y[train], bounds, seed, noise_sd)
        mean, sd[test] = model.predict(X.iloc[test], return_std=True)
        err[test] = y[test] - mean
    return err, sd


def cross_validate(family, X, y, k=5, seed=0, bounds=None, noise_sd=None):
    """k-fold CV RMSE (response units): sqrt of the mean squared out-of-fold prediction error."""
    return math.sqrt(np.mean(cv_predictions(family, X, y, k, seed, bounds, noise_sd)[0] ** 2))


def _run_var(sd, noise_sd):
    """Variance of one run about a prediction with sd of the mean sd: sd^2 + noise_sd^2 (None or nan: 0)."""
    return sd ** 2 + (noise_sd ** 2 if noise_sd is not None and np.isfinite(noise_sd) else 0.0)


def discrepancy_sd(err, sd, noise_sd=None):
    """delta >= 0 (response units) that makes mean(err^2 / (sd^2 + delta^2 + noise_sd^2)) = 1 over
    out-of-fold errors err and sds of the mean sd (n,) (noise_sd: the replicate sd; None or nan: 0);
    0 when the errors are no larger than sd and noise_sd say (a negative variance is not trusted
    from a few folds)."""
    base = _run_var(sd, noise_sd)

    def excess(delta):
        return np.mean(err ** 2 / np.maximum(base + delta * delta, 1e-300)) - 1.0
    if excess(0.0) <= 0.0:
        return 0.0
    return brentq(excess, 0.0, math.sqrt(np.sum(err ** 2)))   # there every term is below 1/n


def _cv_row(family, X, y, k, seed, bounds, noise_sd):
    """compare's columns of one family: cv_rmse, cv_z_rms, cv_within_2sd, discrepancy_sd."""
    err, sd = cv_predictions(family, X, y, k, seed, bounds, noise_sd)
    if not np.all(np.isfinite(sd)):  # a fold with no residual degrees of freedom has no sd
        return math.sqrt(np.mean(err ** 2)), math.nan, math.nan, math.nan
    z = err / np.sqrt(np.maximum(_run_var(sd, noise_sd), 1e-300))
    return (math.sqrt(np.mean(err ** 2)), math.sqrt(np.mean(z ** 2)), float(np.mean(np.abs(z) <= 2.0)),
            discrepancy_sd(err, sd, noise_sd))


def compare(X, y, k=5, seed=0, families=tuple(FAMILIES), bounds=None, tol=0.05, noise_sd=None):
    """Each family cross-validated on the same folds; DataFrame with columns family, cv_rmse,
    cv_z_rms and cv_within_2sd (z = out-of-fold error / sqrt(sd of the mean^2 + noise_sd^2): rms and
    share of |z| <= 2, 1 and 0.95 for an sd that is right), discrepancy_sd (discrepancy_sd()), best.

    best marks the first family, in the given order (simplest first by default), whose cv_rmse is
    within tol (relative) of the smallest; the columns are nan for a family that cannot be fitted
    on some fold (too few runs for its terms)."""
    X, y, bounds = _inputs(X, y, bounds)
    rows = []
    for family in families:
        try:
            rows.append((family, *_cv_row(family, X, y, k, seed, bounds, noise_sd)))
        except ValueError:
            rows.append((family, *[math.nan] * 4))
    table = pd.DataFrame(rows, columns=["family", "cv_rmse", "cv_z_rms", "cv_within_2sd", "discrepancy_sd"])
    ok = table["cv_rmse"] <= table["cv_rmse"].min() * (1.0 + tol)
    table["best"] = ok & (ok.cumsum() == 1)
    return table
