"""Desirability optimum and profiles on two meta-models with a known joint minimum."""
import numpy as np
import pandas as pd
import pytest
from scipy.stats import qmc

from postproc.desirability import d_minimize, optimize, overall, profiles
from postproc.stepwise import fit_stepwise

BOUNDS = {"cc_stat": (0.1, 0.55), "cc_roll": (0.0, 0.1), "ca_stat": (0.1, 0.55), "ca_roll": (0.0, 0.1)}
TARGETS = {"bucket": (0.0, 25.0), "anchor": (0.0, 25.0)}


def code(x, f):
    lo, hi = BOUNDS[f]
    return (2 * x - lo - hi) / (hi - lo)


@pytest.fixture(scope="module")
def models():
    """bucket = 10 + 10 a + 5 b, anchor = 10 - 10 a + 5 b (a, b: coded cc_stat, cc_roll).

    With TARGETS, D = sqrt(dA dB) peaks at a = 0 (cc_stat = 0.325), b = -1 (cc_roll = 0), D = 0.8;
    an arithmetic mean would be flat in a. anchor < 0 at a > 0.5 is clipped to 0."""
    lo, hi = np.array(list(BOUNDS.values())).T
    df = pd.DataFrame(qmc.scale(qmc.LatinHypercube(d=4, seed=3).random(27), lo, hi), columns=list(BOUNDS))
    a, b = code(df["cc_stat"], "cc_stat"), code(df["cc_roll"], "cc_roll")
    noise = np.random.default_rng(3).normal(0.0, 0.05, (2, len(df)))
    df["bucket"] = 10 + 10 * a + 5 * b + noise[0]
    df["anchor"] = 10 - 10 * a + 5 * b + noise[1]
    return [fit_stepwise(df, r, list(BOUNDS), bounds=BOUNDS, cv_folds=None) for r in ("bucket", "anchor")]


def test_d_minimize_endpoints_and_monotone():
    assert d_minimize([-1.0, 2.0, 10.0, 12.0], low=2.0, high=10.0).tolist() == [1.0, 1.0, 0.0, 0.0]
    assert d_minimize(6.0, 2.0, 10.0) == pytest.approx(0.5)
    assert d_minimize(6.0, 2.0, 10.0, s=2.0) == pytest.approx(0.25)
    d = d_minimize(np.linspace(0.0, 12.0, 101), 2.0, 10.0, s=0.5)
    assert np.all(np.diff(d) <= 0) and np.all((0 <= d) & (d <= 1))
    assert d_minimize([1.0, 3.0], 2.0, 2.0).tolist() == [1.0, 0.0]
    with pytest.raises(ValueError, match="low <= high"):
        d_minimize(1.0, 3.0, 2.0)


def test_overall_is_geometric_mean():
    np.testing.assert_allclose(overall([np.array([0.25, 1.0, 0.5]), np.array([1.0, 0.0, 0.5])]), [0.5, 0.0, 0.5])


def test_optimum_is_known_trade_off(models):
    res = optimize(models, BOUNDS, targets=TARGETS)
    assert len(res["samples"]) == 5000
    assert code(res["best"]["cc_stat"], "cc_stat") == pytest.approx(0.0, abs=0.2)
    assert code(res["best"]["cc_roll"], "cc_roll") == pytest.approx(-1.0, abs=0.02)
    assert res["best_desirability"] == pytest.approx(0.8, abs=0.01)
    assert res["best_predictions"]["bucket"] == pytest.approx(5.0, abs=1.0)
    assert res["best_desirability"] == res["samples"]["D"].max()


def test_predictions_clipped_and_default_targets_are_sample_range(models):
    res = optimize(models, BOUNDS, n=2000, seed=1)
    s = res["samples"]
    assert s["pred_anchor"].min() == 0.0
    for r in ("bucket", "anchor"):
        assert res["targets"][r] == (s[f"pred_{r}"].min(), s[f"pred_{r}"].max())
        assert s[f"d_{r}"][s[f"pred_{r}"].idxmin()] == 1.0 and s[f"d_{r}"][s[f"pred_{r}"].idxmax()] == 0.0
    assert code(res["best"]["cc_roll"], "cc_roll") < -0.8


def test_same_seed_same_output(models):
    a, b = (optimize(models, BOUNDS, n=500, seed=11) for _ in range(2))
    pd.testing.assert_frame_equal(a.pop("samples"), b.pop("samples"))
    assert a == b
    assert optimize(models, BOUNDS, n=500, seed=12)["best"] != a["best"]


def test_unknown_target_is_named(models):
    with pytest.raises(ValueError, match="buckett"):
        optimize(models, BOUNDS, n=10, targets={"buckett": (0.0, 1.0)})


def test_profiles_pass_through_optimum(models):
    res = optimize(models, BOUNDS, targets=TARGETS)
    prof = profiles(models, res["best"], BOUNDS, n=21, targets=res["targets"])
    assert list(prof) == list(BOUNDS)
    for f, (lo, hi) in BOUNDS.items():
        p = prof[f]
        assert p.shape == (22, len(BOUNDS) + 5)
        assert p[f].iloc[0] == lo and p[f].iloc[-1] == hi and p[f].is_monotonic_increasing
        for g in BOUNDS:
            if g != f:
                assert (p[g] == res["best"][g]).all()
        at_best = p[p[f] == res["best"][f]]
        assert at_best["D"].iloc[0] == pytest.approx(res["best_desirability"], rel=1e-12)
        assert at_best["pred_bucket"].iloc[0] == pytest.approx(res["best_predictions"]["bucket"], rel=1e-12)
    # the cc_stat profile follows the known clipped line max(0, 10 + 10 a + 5 b)
    p = prof["cc_stat"]
    expected = np.clip(10 + 10 * code(p["cc_stat"], "cc_stat") + 5 * code(p["cc_roll"], "cc_roll"), 0, None)
    np.testing.assert_allclose(p["pred_bucket"], expected, atol=0.2)


def test_plateau_ties_and_unused_factors():
    """bucket = 100 - 300 b (clipped at 0 for b > 1/3) and a flat anchor model: D = 1 on a whole
    plateau; the tie goes to the lowest unclipped prediction (b at its top), and the factors no
    model uses (cc_stat, ca_stat, ca_roll) sit at the centre of their bounds."""
    lo, hi = np.array(list(BOUNDS.values())).T
    df = pd.DataFrame(qmc.scale(qmc.LatinHypercube(d=4, seed=5).random(27), lo, hi), columns=list(BOUNDS))
    b = code(df["cc_roll"], "cc_roll")
    df["bucket"] = 100 - 300 * b + np.random.default_rng(5).normal(0, 0.1, len(df))
    df["anchor"] = 50 + np.random.default_rng(6).normal(0, 0.1, len(df))
    ms = [fit_stepwise(df, r, list(BOUNDS), bounds=BOUNDS, cv_folds=None) for r in ("bucket", "anchor")]
    assert ms[0].terms == ["cc_roll"] and ms[1].terms == []
    opt = optimize(ms, BOUNDS, n=2000, seed=1)
    assert opt["best_desirability"] == pytest.approx(1.0)
    assert opt["best"]["cc_roll"] > 0.099                       # deepest into the plateau, not its edge
    assert opt["free_factors"] == ["cc_stat", "ca_stat", "ca_roll"]
    assert opt["best"]["cc_stat"] == pytest.approx(0.325) and opt["best"]["ca_roll"] == pytest.approx(0.05)
