"""Sobol indices via SALib against the analytic values of the Ishigami function."""
import numpy as np
import pytest
from SALib.test_functions import Ishigami

from postproc.sensitivity import sobol_indices

BOUNDS = {f"x{i}": (-np.pi, np.pi) for i in (1, 2, 3)}
# analytic indices for a = 7, b = 0.1 (Ishigami & Homma 1990)
S1 = [0.314, 0.442, 0.0]
ST = [0.558, 0.442, 0.244]
SLACK = 0.01  # rounding of the analytic values plus a little


def ishigami(X):
    return Ishigami.evaluate(X.to_numpy())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ishigami_indices_within_confidence(seed):
    table = sobol_indices(ishigami, BOUNDS, n=8192, seed=seed)
    assert list(table.columns) == ["factor", "S1", "S1_conf", "ST", "ST_conf"]
    assert list(table["factor"]) == list(BOUNDS)
    assert (table[["S1_conf", "ST_conf"]] < 0.05).all().all()  # intervals tight enough to mean something
    assert np.all(np.abs(table["S1"] - S1) <= table["S1_conf"] + SLACK)
    assert np.all(np.abs(table["ST"] - ST) <= table["ST_conf"] + SLACK)


def test_seeded_and_on_a_surrogate_like_callable():
    calls = []

    def linear(X):
        calls.append(len(X))
        return 2.0 * X["x1"].to_numpy() + X["x2"].to_numpy()

    bounds = {"x1": (0.0, 1.0), "x2": (0.0, 1.0), "x3": (0.0, 1.0)}
    a, b = sobol_indices(linear, bounds, n=256, seed=4), sobol_indices(linear, bounds, n=256, seed=4)
    assert a.equals(b) and calls == [256 * 5, 256 * 5]
    # additive: S1 = ST = 4/5, 1/5, 0
    assert np.allclose(a["S1"], [0.8, 0.2, 0.0], atol=0.05) and np.allclose(a["ST"], [0.8, 0.2, 0.0], atol=0.05)
