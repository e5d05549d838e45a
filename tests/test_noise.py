"""Replicate noise floor and pure-error lack-of-fit test on responses with known noise."""
import math

import numpy as np
import pytest

from postproc.noise import lack_of_fit, noise_floor

SD = 0.7  # true replicate noise sd, response units


def test_noise_floor_recovers_known_sd():
    rng = np.random.default_rng(1)
    out = noise_floor(42.0 + rng.normal(0.0, SD, 400))
    assert out["n"] == 400
    # relative standard error of a sample sd is 1/sqrt(2(n-1)) = 3.5%; allow 3 of them
    assert abs(out["sd"] - SD) < 0.11 * SD
    assert abs(out["mean"] - 42.0) < 3 * SD / math.sqrt(400)


def test_noise_floor_small_and_nan():
    assert noise_floor([1.0, 3.0, np.nan]) == {"mean": 2.0, "sd": math.sqrt(2.0), "n": 2}
    assert math.isnan(noise_floor([5.0])["sd"])


def design(seed, points=12, reps=4):
    """points distinct settings of 4 factors in [0, 1], each repeated reps times."""
    X = np.random.default_rng(seed).uniform(0.0, 1.0, (points, 4))
    return np.repeat(X, reps, axis=0)


def linear_lof(X, y):
    """Lack-of-fit of an OLS plane (5 parameters) fitted to y."""
    A = np.column_stack([np.ones(len(y)), X])
    beta = np.linalg.lstsq(A, y, rcond=None)[0]
    return lack_of_fit(X, y, A @ beta, A.shape[1])


def response(X, curvature, seed):
    return 10 + 3 * X[:, 0] - 2 * X[:, 1] + curvature * (X[:, 2] - 0.5) ** 2 \
        + np.random.default_rng(seed).normal(0.0, SD, len(X))


def test_pooled_pure_error_recovers_sd():
    X = design(2, points=30, reps=5)
    out = linear_lof(X, response(X, 0.0, 3))
    assert (out["n"], out["n_distinct"], out["df_pe"], out["df_lof"]) == (150, 30, 120, 25)
    assert out["ss_resid"] == pytest.approx(out["ss_pe"] + out["ss_lof"])
    assert abs(out["pure_error_sd"] - SD) < 0.2 * SD  # 120 df: relative SE 6.5%


def test_lack_of_fit_flags_curvature_not_a_plane():
    X = design(4)
    assert linear_lof(X, response(X, 40.0, 5))["p"] < 0.05  # measured p = 2e-20
    assert linear_lof(X, response(X, 0.0, 5))["p"] > 0.05  # measured p = 0.72
    # the test holds its level: on a plane it rejects in 5.5% of these 200 seeds (nominal 5%)
    rejected = np.mean([linear_lof(design(s), response(design(s), 0.0, s))["p"] < 0.05 for s in range(200)])
    assert rejected < 0.12


def test_lack_of_fit_needs_replicates_and_df():
    X = np.random.default_rng(0).uniform(size=(10, 4))
    with pytest.raises(ValueError, match="replicates"):
        lack_of_fit(X, np.zeros(10), np.zeros(10), 5)
    with pytest.raises(ValueError, match="parameters"):
        lack_of_fit(np.repeat(X[:5], 2, axis=0), np.zeros(10), np.zeros(10), 5)
