"""Stepwise OLS meta-model: term recovery, error rates, heredity, CV and predictions vs statsmodels."""
import json

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf
from scipy.stats import qmc
from statsmodels.stats.outliers_influence import OLSInfluence

from postproc.stepwise import candidate_terms, fit_stepwise

BOUNDS = {"cc_stat": (0.1, 0.55), "cc_roll": (0.0, 0.1), "ca_stat": (0.1, 0.55), "ca_roll": (0.0, 0.1)}
FACTORS = list(BOUNDS)
# Known model in coded units; ca_roll is needed so that ca_stat:ca_roll can enter by heredity.
TRUE = {"Intercept": 300.0, "cc_stat": 120.0, "cc_roll": 80.0, "ca_stat": -60.0, "ca_roll": 25.0,
        "cc_stat:cc_roll": 50.0, "ca_stat:ca_roll": 40.0}
NOISE_SD = 2.0


def coded(df):
    return pd.DataFrame({f: (2 * df[f] - lo - hi) / (hi - lo) for f, (lo, hi) in BOUNDS.items()})


def true_response(df, coefs):
    c = coded(df)
    return coefs["Intercept"] + sum(v * np.prod([c[f] for f in t.split(":")], axis=0)
                                    for t, v in coefs.items() if t != "Intercept")


def lhs(seed, n=27):
    """Seeded Latin hypercube over BOUNDS, raw units."""
    lo, hi = np.array(list(BOUNDS.values())).T
    return pd.DataFrame(qmc.scale(qmc.LatinHypercube(d=4, seed=seed).random(n), lo, hi), columns=FACTORS)


def noisy(seed, coefs=TRUE, sd=NOISE_SD):
    df = lhs(seed)
    df["y"] = true_response(df, coefs) + np.random.default_rng(seed).normal(0.0, sd, len(df))
    return df


def heredity_ok(terms):
    return all(f in terms for t in terms if ":" in t for f in t.split(":"))


def test_candidate_terms_order():
    assert candidate_terms(["a", "b", "c"]) == ["a", "b", "c", "a:b", "a:c", "b:c"]


def test_recovers_known_model():
    m = fit_stepwise(noisy(1), "y", FACTORS, bounds=BOUNDS)
    assert set(m.terms) == set(TRUE) - {"Intercept"}
    assert m.terms.index("ca_roll") < m.terms.index("ca_stat:ca_roll")
    for k, v in TRUE.items():
        assert m.coefficients[k] == pytest.approx(v, abs=2 * NOISE_SD), k  # ~3.5 standard errors
    assert m.r2 > 0.95 and m.adj_r2 <= m.r2
    assert m.rmse == pytest.approx(NOISE_SD, rel=0.5)
    corners = pd.DataFrame({f: [lo, hi, lo] for f, (lo, hi) in BOUNDS.items()})
    np.testing.assert_allclose(m.predict(corners), true_response(corners, TRUE), atol=3.0)


def test_true_terms_found_over_many_designs():
    """Strong effects always enter; spurious interactions only at roughly the p_enter rate."""
    fits = [fit_stepwise(noisy(s), "y", FACTORS, bounds=BOUNDS, cv_folds=None) for s in range(20)]
    assert all(set(TRUE) - {"Intercept"} <= set(m.terms) for m in fits)
    assert np.mean([len(m.terms) == len(TRUE) - 1 for m in fits]) >= 0.6


def test_pure_noise_selects_almost_nothing():
    rng = np.random.default_rng(5)
    fits = []
    for s in range(100):
        df = lhs(s)
        df["y"] = rng.normal(0.0, 1.0, len(df))
        fits.append(fit_stepwise(df, "y", FACTORS, bounds=BOUNDS, cv_folds=None))
    # Under H0 the first step tests 4 mains at p_enter = 0.05: P(anything enters) ~ 1 - 0.95**4 = 0.19.
    assert 0.08 <= np.mean([bool(m.terms) for m in fits]) <= 0.30
    assert max(len(m.terms) for m in fits) <= 3


@pytest.mark.parametrize("seed", range(5))
def test_pure_noise_cv_rmse_not_below_rmse(seed):
    df = lhs(seed)
    df["y"] = np.random.default_rng(100 + seed).normal(0.0, 1.0, len(df))
    m = fit_stepwise(df, "y", FACTORS, bounds=BOUNDS)
    assert len(m.terms) <= 2
    assert m.cv_rmse >= m.rmse


def test_overfitted_model_has_large_cv_rmse():
    df = lhs(3)
    df["y"] = np.random.default_rng(103).normal(0.0, 1.0, len(df))
    m = fit_stepwise(df, "y", FACTORS, bounds=BOUNDS, p_enter=0.5, p_leave=0.5)
    assert len(m.terms) >= 4
    assert m.cv_rmse > 1.5 * m.rmse


def test_leave_one_out_cv_of_full_model_equals_press():
    """p_enter = p_leave = 1 keeps all 10 terms in every fold; LOO error is then e_i / (1 - h_ii)."""
    df = noisy(2)
    m = fit_stepwise(df, "y", FACTORS, bounds=BOUNDS, p_enter=1.0, p_leave=1.0, cv_folds=len(df))
    assert len(m.terms) == 10
    full = smf.ols("y ~ " + " + ".join(t.replace(":", "*") for t in candidate_terms(FACTORS)), data=df).fit()
    assert m.cv_rmse == pytest.approx(np.sqrt(np.mean(OLSInfluence(full).resid_press ** 2)), rel=1e-9)


def test_leave_one_out_cv_of_intercept_only_model():
    df = lhs(4)
    y = df["y"] = np.random.default_rng(4).normal(0.0, 1.0, len(df))
    m = fit_stepwise(df, "y", FACTORS, p_enter=1e-12, cv_folds=len(df))
    n = len(y)
    assert m.terms == [] and m.r2 == 0.0
    assert m.cv_rmse == pytest.approx(np.sqrt(np.mean((y - y.mean()) ** 2)) * n / (n - 1), rel=1e-12)


@pytest.mark.parametrize("p_enter, p_leave", [(0.05, 0.1), (0.3, 0.35)])
def test_final_model_obeys_heredity_and_stopping_rule(p_enter, p_leave):
    """Random models rich in interactions: result respects heredity and is a stepwise fixed point."""
    for seed in range(15):
        rng = np.random.default_rng(seed)
        df = lhs(seed)
        c = coded(df).to_numpy()
        df["y"] = (c @ rng.normal(0, 1, 4) + (c[:, [0, 0, 1, 2]] * c[:, [1, 3, 2, 3]]) @ rng.normal(0, 3, 4)
                   + rng.normal(0, 1, len(df)))
        m = fit_stepwise(df, "y", FACTORS, p_enter=p_enter, p_leave=p_leave, cv_folds=None)
        assert heredity_ok(m.terms), (seed, m.terms)
        data = coded(df).assign(y=df["y"])
        fit = smf.ols("y ~ " + " + ".join(m.terms or ["1"]), data=data).fit()
        removable = [t for t in m.terms if not any(t != u and t in u.split(":") for u in m.terms)]
        assert all(fit.pvalues[t] <= p_leave for t in removable), seed
        for t in candidate_terms(FACTORS):
            if t not in m.terms and heredity_ok(m.terms + [t]):
                p = smf.ols("y ~ " + " + ".join(m.terms + [t]), data=data).fit().pvalues[t]
                assert p >= p_enter, (seed, t)


def test_predict_matches_statsmodels_on_raw_values():
    """Coding is affine and the model is hierarchical, so a raw-unit fit of the same terms is identical."""
    df = noisy(7)
    m = fit_stepwise(df, "y", FACTORS)
    raw = smf.ols("y ~ " + " + ".join(m.terms), data=df).fit()
    np.testing.assert_allclose(m.predict(df), raw.fittedvalues, rtol=1e-10)
    np.testing.assert_allclose(m.predict({f: df[f].to_numpy() for f in FACTORS}), raw.fittedvalues, rtol=1e-10)
    assert m.r2 == pytest.approx(raw.rsquared, rel=1e-10)
    assert m.rmse == pytest.approx(np.sqrt(raw.ssr / raw.df_resid), rel=1e-10)
    assert m.bounds == {f: (df[f].min(), df[f].max()) for f in FACTORS}


def test_too_few_points_gives_intercept_only():
    df = lhs(0, n=2).assign(y=[1.0, 3.0])
    m = fit_stepwise(df, "y", FACTORS)
    assert m.terms == [] and m.r2 == 0.0 and m.coefficients == {"Intercept": pytest.approx(2.0)}
    np.testing.assert_allclose(m.predict(lhs(9, n=4)), 2.0)
    assert np.isnan(m.cv_rmse)
    assert json.loads(json.dumps(m.to_dict(), allow_nan=False))["cv_rmse"] is None


def test_to_dict_is_json_safe():
    m = fit_stepwise(noisy(1), "y", FACTORS, bounds=BOUNDS)
    d = json.loads(json.dumps(m.to_dict(), allow_nan=False))
    assert d["terms"] == m.terms and d["bounds"]["cc_roll"] == [0.0, 0.1]
    assert d["coefficients"] == pytest.approx(m.coefficients) and d["cv_rmse"] == pytest.approx(m.cv_rmse)


@pytest.mark.parametrize("column, spoil", [
    ("y", lambda df: df.drop(columns="y")),
    ("ca_roll", lambda df: df.drop(columns="ca_roll")),
    ("y", lambda df: df.assign(y=df["y"].where(df.index != 3))),
    ("cc_stat", lambda df: df.assign(cc_stat=df["cc_stat"].where(df.index != 0))),
])
def test_bad_column_is_named(column, spoil):
    with pytest.raises(ValueError, match=f"'{column}'"):
        fit_stepwise(spoil(noisy(1)), "y", FACTORS)


def test_predict_missing_factor_is_named():
    m = fit_stepwise(noisy(1), "y", FACTORS)
    with pytest.raises(ValueError, match="'ca_stat'"):
        m.predict(noisy(1).drop(columns="ca_stat"))
