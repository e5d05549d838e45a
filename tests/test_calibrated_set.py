"""Calibrated set: coverage of known true parameters over seeded repetitions, verdicts, empty set."""
import itertools

import numpy as np
import pandas as pd
import pytest

from postproc import surrogates
from core.problem import CalibrationProblem
from postproc.calibrated_set import calibrated_set

BOUNDS = {"a": (0.1, 0.5), "b": (0.0, 0.1), "c": (0.2, 0.6)}  # c has no effect on either angle
LO, HI = np.array(list(BOUNDS.values())).T
SEED_SD, LAB_SD = 0.5, 0.8  # deg
# 3-level full factorial, every point run twice (two seeds)
DESIGN = pd.DataFrame(list(itertools.product(*[np.linspace(lo, hi, 3) for lo, hi in BOUNDS.values()])) * 2,
                      columns=list(BOUNDS))


def angles(X):
    """Known noise-free bucket and anchor angles of repose (deg)."""
    u = (X[list(BOUNDS)].to_numpy() - LO) / (HI - LO)
    return {"bucket": 30 + 10 * u[:, 0] + 4 * u[:, 1] + 3 * u[:, 0] ** 2,
            "anchor": 25 + 4 * u[:, 0] - 9 * u[:, 1] + 2 * u[:, 0] * u[:, 1]}


def experiment(rep, family="quadratic", n=5000):
    """Surrogates fitted to noisy runs of DESIGN, lab targets measured at a random true parameter set."""
    rng = np.random.default_rng(rep)
    theta = pd.DataFrame([LO + (HI - LO) * rng.uniform(0.2, 0.8, len(BOUNDS))], columns=list(BOUNDS))
    runs = angles(DESIGN)
    models = {r: surrogates.fit(family, DESIGN, y + rng.normal(0.0, SEED_SD, len(y)), BOUNDS, seed=rep)
              for r, y in runs.items()}
    targets = {r: (float(y[0] + rng.normal(0.0, LAB_SD)), LAB_SD) for r, y in angles(theta).items()}
    out = calibrated_set(models, CalibrationProblem(BOUNDS, targets, {r: SEED_SD for r in runs}, rep), n=n)
    return theta.iloc[0], out


def covered(theta, factors):
    return all(row.lo <= theta[row.factor] <= row.hi for row in factors.itertuples())


def test_covers_true_parameters_in_most_repetitions():
    results = [experiment(rep) for rep in range(50)]
    coverage = np.mean([covered(theta, out["factors"]) for theta, out in results])
    assert coverage >= 0.8  # measured: 0.96 (48 of 50)
    verdicts = pd.DataFrame([out["factors"].set_index("factor")["verdict"] for _, out in results])
    # not trivially the whole box: a and b are constrained, the inert c is not
    assert verdicts["a"].isin(["pinned", "loosely pinned"]).all()
    assert verdicts["b"].isin(["pinned", "loosely pinned"]).all()
    assert (verdicts["c"] == "not identified").all()
    assert max(out["acceptance"] for _, out in results) < 0.3


def test_gp_surrogates_and_output_shape():
    theta, out = experiment(0, family="gp", n=2000)
    acc, tab = out["accepted"], out["factors"]
    assert covered(theta, tab)
    assert list(acc.columns) == ["a", "b", "c"] + [f"{p}_{r}" for r in ("bucket", "anchor")
                                                   for p in ("pred", "sd", "z")]
    assert len(acc) == round(out["acceptance"] * out["n_sampled"])
    assert (acc[["z_bucket", "z_anchor"]].abs() <= 2).all().all()
    assert list(tab.columns) == ["factor", "lo", "hi", "frac", "verdict", "text"]
    assert tab["text"].str.startswith(tuple(BOUNDS)).all() and tab["text"].str.endswith(".").all()


def exact_models():
    """Noise-free quadratic surrogates of both angles."""
    return {r: surrogates.fit("quadratic", DESIGN, y, BOUNDS) for r, y in angles(DESIGN).items()}


def test_k_widens_the_set():
    targets = {"bucket": (36.0, LAB_SD), "anchor": (26.0, LAB_SD)}
    sizes = [calibrated_set(exact_models(), CalibrationProblem(BOUNDS, targets, {"bucket": SEED_SD, "anchor": SEED_SD},
                                                               0, k), n=3000)["acceptance"] for k in (1.0, 2.0, 3.0)]
    assert 0 < sizes[0] < sizes[1] < sizes[2]


def test_empty_set():
    models = exact_models()
    out = calibrated_set(models, CalibrationProblem(BOUNDS, {"bucket": (80.0, 1.0), "anchor": (26.0, 1.0)},
                                                    {"bucket": SEED_SD, "anchor": SEED_SD}, 0), n=2000)
    assert out["accepted"].empty and out["acceptance"] == 0.0
    assert (out["factors"]["verdict"] == "empty: no parameter set matches both targets").all()
    assert out["factors"][["lo", "hi", "frac"]].isna().all().all()
    near = out["nearest"]                     # the closest the surrogates come: the bucket's upper bound
    assert near["pred_bucket"] == pytest.approx(47.0, abs=0.5) and near["z_bucket"] < -2
    assert near["a"] == pytest.approx(BOUNDS["a"][1], abs=0.02) and near["b"] == pytest.approx(BOUNDS["b"][1], abs=0.005)
    with pytest.raises(ValueError, match="anchor"):
        calibrated_set(models, CalibrationProblem(BOUNDS, {"bucket": (30.0, 1.0)}, {"bucket": SEED_SD, "anchor": SEED_SD}, 0))
