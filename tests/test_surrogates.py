"""Surrogate families: CV model choice on curved and linear responses, predictive sd, interface."""
import numpy as np
import pandas as pd
import pytest
from scipy.stats import qmc

from postproc import surrogates
from postproc.stepwise import fit_stepwise

BOUNDS = {"cc_stat": (0.1, 0.55), "cc_roll": (0.0, 0.1), "ca_stat": (0.1, 0.55), "ca_roll": (0.0, 0.1)}
LO, HI = np.array(list(BOUNDS.values())).T
NOISE_SD = 0.3  # deg


def lhs(seed, n=40):
    return pd.DataFrame(qmc.scale(qmc.LatinHypercube(d=4, seed=seed).random(n), LO, HI), columns=list(BOUNDS))


def unit(X):
    return (X[list(BOUNDS)].to_numpy() - LO) / (HI - LO)


def curved(X):
    u = unit(X)
    return 30 + 4 * np.sin(2 * np.pi * u[:, 0]) + 3 * np.cos(3 * u[:, 1])


def linear(X):
    u = unit(X)
    return 30 + 8 * u[:, 0] - 5 * u[:, 1] + 3 * u[:, 2]


def noisy(f, X, seed):
    return f(X) + np.random.default_rng(seed).normal(0.0, NOISE_SD, len(X))


@pytest.mark.parametrize("seed", [0, 1])
def test_gp_wins_cv_on_curved_response(seed):
    X = lhs(seed)
    table = surrogates.compare(X, noisy(curved, X, seed), k=5, seed=seed, bounds=BOUNDS).set_index("family")
    assert table["best"].sum() == 1 and table["best"]["gp"]
    # measured CV RMSE (deg), seed 0 / 1: gp 0.35 / 0.41, stepwise 1.83 / 1.56, quadratic 3.09 / 2.08
    assert table["cv_rmse"]["gp"] < 0.5 * table["cv_rmse"].drop("gp").min()
    assert table["cv_rmse"]["gp"] < 2 * NOISE_SD


@pytest.mark.parametrize("seed", [0, 2])
def test_stepwise_wins_or_ties_on_linear_response(seed):
    X = lhs(seed)
    table = surrogates.compare(X, noisy(linear, X, seed), k=5, seed=seed, bounds=BOUNDS).set_index("family")
    # "tie" = within 5% of the best CV RMSE, compare's default tol. Measured (deg): seed 0 stepwise
    # 0.252 (best), gp 0.260, quadratic 0.346; seed 2 gp 0.340, stepwise 0.348 (+2.3%: a tie that
    # compare's simplest-first rule gives to stepwise), quadratic 0.377
    assert table["cv_rmse"]["stepwise"] <= 1.05 * table["cv_rmse"].min()
    assert table["best"]["stepwise"]


def test_predictive_sd_and_noise_part():
    X, Xnew = lhs(3, n=60), lhs(4, n=200)
    y = noisy(curved, X, 3)
    for family in surrogates.FAMILIES:
        model = surrogates.fit(family, X, y, BOUNDS, seed=3)
        assert model.family == family and model.factors == list(BOUNDS)
        mean, sd = model.predict(Xnew, return_std=True)
        _, sd_run = model.predict(Xnew, return_std=True, noise=True)
        assert mean.shape == sd.shape == (200,)
        assert np.allclose(mean, model.predict(Xnew))
        assert np.all(sd > 0) and np.all(sd_run > sd)
    gp = surrogates.fit("gp", X, y, BOUNDS, seed=3)
    assert 0.5 * NOISE_SD < gp.noise_sd < 2 * NOISE_SD
    _, sd = gp.predict(Xnew, return_std=True)
    _, sd_run = gp.predict(Xnew, return_std=True, noise=True)
    assert np.allclose(sd_run ** 2 - sd ** 2, gp.noise_sd ** 2)
    # the model sd covers the true curve: 92.5% of the new points lie within 2 sd (measured)
    mean, sd = gp.predict(Xnew, return_std=True)
    assert np.mean(np.abs(mean - curved(Xnew)) <= 2 * sd) > 0.8


def test_discrepancy_sd_makes_the_out_of_fold_errors_as_large_as_the_sd():
    rng = np.random.default_rng(0)
    sd = rng.uniform(0.3, 0.7, 100_000)
    err = rng.normal(0.0, np.sqrt(sd ** 2 + 0.8 ** 2 + 1.0))      # a model that misses by 0.8 more than its sd
    delta = surrogates.discrepancy_sd(err, sd, noise_sd=1.0)
    assert np.mean(err ** 2 / (sd ** 2 + delta ** 2 + 1.0)) == pytest.approx(1.0, abs=1e-9)
    assert delta == pytest.approx(0.8, abs=0.03)
    assert surrogates.discrepancy_sd(0.5 * err, sd, noise_sd=1.5) == 0.0          # never a negative variance
    one = surrogates.discrepancy_sd(np.array([3.0]), np.zeros(1))                  # no sd, no noise: |err|
    assert one == pytest.approx(3.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_cv_flags_a_model_surer_than_its_errors(seed):
    X, Xnew = lhs(seed), lhs(seed + 10, n=50)
    y = noisy(curved, X, seed)
    table = surrogates.compare(X, y, k=5, seed=seed, bounds=BOUNDS, noise_sd=NOISE_SD).set_index("family")
    # measured, seed 0 / 1: stepwise within 2 sd 0.40 / 0.50, discrepancy 1.72 / 1.42 deg; gp 0.975 / 0.85, 0 / 0.20
    assert table["cv_within_2sd"]["stepwise"] <= 0.6 and table["discrepancy_sd"]["stepwise"] > 1.0
    assert table["cv_within_2sd"]["gp"] >= 0.8 and table["discrepancy_sd"]["gp"] < 0.5
    delta = table["discrepancy_sd"]["stepwise"]
    plain, wide = (surrogates.fit("stepwise", X, y, BOUNDS, discrepancy_sd=d) for d in (0.0, delta))
    (m0, sd0), (m1, sd1) = plain.predict(Xnew, return_std=True), wide.predict(Xnew, return_std=True)
    assert np.array_equal(m0, m1) and np.allclose(sd1 ** 2, sd0 ** 2 + delta ** 2)
    _, run0 = plain.predict(Xnew, return_std=True, noise=True)
    _, run1 = wide.predict(Xnew, return_std=True, noise=True)
    assert np.allclose(run1 ** 2 - sd1 ** 2, run0 ** 2 - sd0 ** 2)        # the residual part is unchanged
    # with the discrepancy the sd covers the true curve, without it not (measured: 0.96 / 0.80 vs 0.28 / 0.32)
    assert np.mean(np.abs(m1 - curved(Xnew)) <= 2 * sd1) > 0.75 and np.mean(np.abs(m0 - curved(Xnew)) <= 2 * sd0) < 0.5


def test_linear_families_match_statsmodels_and_stepwise():
    X = lhs(5)
    y = noisy(linear, X, 5)
    quad = surrogates.fit("quadratic", X, y, BOUNDS)
    assert len(quad.terms) == 4 + 4 + 6
    assert np.allclose(quad.predict(X), y - quad.result.resid)
    step = surrogates.fit("stepwise", X, y, BOUNDS)
    meta = fit_stepwise(X.assign(y=y), "y", list(BOUNDS), BOUNDS, cv_folds=None)
    assert step.terms == meta.terms and np.allclose(step.predict(X), meta.predict(X))


def test_arrays_cross_validate_and_errors():
    X = lhs(6)
    y = noisy(linear, X, 6)
    model = surrogates.fit("stepwise", X.to_numpy(), y, BOUNDS)
    assert np.allclose(model.predict(X.to_numpy()), model.predict(X))
    assert surrogates.cross_validate("stepwise", X, y, k=4, seed=1) == surrogates.cross_validate(
        "stepwise", X, y, k=4, seed=1)
    with pytest.raises(ValueError, match="unknown surrogate family"):
        surrogates.fit("spline", X, y)
    with pytest.raises(ValueError, match="cannot fit"):
        surrogates.fit("quadratic", X.iloc[:12], y[:12], BOUNDS)
    table = surrogates.compare(X.iloc[:15], y[:15], k=3, seed=0, families=("quadratic", "stepwise"), bounds=BOUNDS)
    assert np.isnan(table["cv_rmse"][0]) and list(table["best"]) == [False, True]


def test_gp_given_the_replicate_sd_does_not_interpolate_the_noise():
    """11 runs with seed noise sd 1: a free GP explains the noise away (white-noise sd ~0.003 in
    4 of 6 seeds, measured); given the replicate sd it keeps at least NOISE_FLOOR of it."""
    collapsed = 0
    for seed in range(6):
        X = lhs(seed, n=11)
        y = curved(X) + np.random.default_rng(seed).normal(0.0, 1.0, 11)
        collapsed += surrogates.fit("gp", X, y, BOUNDS, seed=seed).noise_sd < 0.1
        floored = surrogates.fit("gp", X, y, BOUNDS, seed=seed, noise_sd=1.0)
        assert floored.noise_sd >= surrogates.NOISE_FLOOR * 1.0 - 1e-6
    assert collapsed >= 3


def saturating(X):
    """An angle of repose [deg] steep at low friction and flat at high (as the quick bucket's in cc_stat and
    ca_stat): each friction's effect 1 - exp(-u / 0.15) of its unit coordinate u."""
    u = unit(X)
    return 12 + 14 * (1 - np.exp(-u[:, 0] / 0.15)) + 8 * (1 - np.exp(-u[:, 2] / 0.15)) + 3 * u[:, 1]


def test_warped_gp_predicts_a_saturating_angle_better_from_few_runs():
    ratios = []
    for seed in range(8):
        X, Xnew = lhs(seed, n=16), lhs(seed + 10, n=400)
        y = saturating(X) + np.random.default_rng(seed).normal(0.0, 1.0, len(X))
        rmse = {w: np.sqrt(np.mean((surrogates.fit("gp", X, y, BOUNDS, seed, noise_sd=1.0, warp=w).predict(Xnew)
                                    - saturating(Xnew)) ** 2)) for w in (1.0, 1 / 3)}
        ratios.append(rmse[1 / 3] / rmse[1.0])
    # measured: warped / unwarped RMSE 0.38-0.87 over the 8 seeds, mean 0.64
    assert max(ratios) < 1 and np.mean(ratios) < 0.75, ratios


def test_the_config_warp_reaches_the_calibrations_gps():
    from core import config
    from core.problem import CalibrationProblem
    from doe.sequential import fit_models
    cfg = config.load()
    problem = CalibrationProblem.of(cfg, {"bucket_aor_deg": 1.0, "anchor_aor_deg": 1.0})
    assert problem.warp == cfg["analysis"]["gp_warp"] < 1
    X = lhs(0, n=12)
    models = fit_models(X, {"bucket_aor_deg": saturating(X), "anchor_aor_deg": linear(X)}, problem)
    assert {m.warp for m in models.values()} == {problem.warp}
    assert np.allclose(models["bucket_aor_deg"]._unit(X), unit(X) ** problem.warp)
