"""Two-fidelity calibration on a synthetic problem (no YADE): the reduced rigs are a biased, scaled,
noisy version of the full-size response; the rounds reach the true calibrated set with at most half
the full-size runs a full-size-only sequential calibration needs; the model's forms and resume."""
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd
import pytest

from doe import multifidelity as mf
from doe import sequential
from postproc import multifidelity as model
from core.problem import CalibrationProblem
from test_sequential import BOUNDS, F, LINEAR, SEED_SD, SEEDS, TARGETS, Problem, angles, calibration

LOW_BIAS = {"bucket_aor_deg": 4.0, "anchor_aor_deg": 3.0}   # deg
TABLE2 = {"cc_stat": 0.169, "cc_roll": 0.0045, "ca_stat": 0.145, "ca_roll": 0.1}   # config [pairs]
HIGH_CORNER = {f: hi for f, (lo, hi) in BOUNDS.items()}
Q, BUDGET = 1, 14          # full-size rounds of one point (a run per rig: 2 cores), at most 14 points


def low_angles(X):
    """The reduced rigs: 0.9 x the full-size angle + a bias + a trend along cc_stat of 3 deg per unit,
    so that high = rho low + delta has rho = 1.11 and a linear delta (the quick rigs read ~1 deg high)."""
    x = X[F].to_numpy()
    return {r: 0.9 * y + LOW_BIAS[r] + 3.0 * x[:, 0] for r, y in angles(X).items()}


LOW = Problem(low_angles)


def low_data(seed):
    """The low-fidelity calibration's runs: doe.sequential's rounds on the reduced rigs (8 + 2 per round, <= 20)."""
    recs = sequential.run_rounds(LOW.evaluator(1000 + seed), calibration(1000 + seed), 8, 2, 20)
    runs = pd.concat([r["new"] for r in recs], ignore_index=True)
    return {r: (runs[F], runs[r].to_numpy()) for r in TARGETS}


def references(evaluate):
    """Round 0: the full-size runs at Table 2 and at the high corner (the committed references)."""
    X = pd.DataFrame([TABLE2, HIGH_CORNER])
    return X.assign(**evaluate(X))


def two_fidelity(seed, state=None, evaluate=None):
    high = LINEAR.evaluator(seed)
    return mf.run_rounds(evaluate or (lambda points, r: high(points)), low_data(seed), references(high),
                         calibration(seed), SEED_SD, Q, BUDGET, state=state)


def _repetition(seed):
    """(seed, two-fidelity records without their models, full-size-only sequential records)."""
    two = [{k: v for k, v in r.items() if k not in ("models", "kept")} for r in two_fidelity(seed)]
    return seed, two, LINEAR.rounds(seed)


@pytest.fixture(scope="module")
def study():
    """Per seed: (two-fidelity records, full-size-only sequential records) on the same full-size problem;
    the seeds run in up to 4 processes."""
    out = {}
    with ProcessPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:
        for seed, two, one in pool.map(_repetition, SEEDS):
            print(f"\nseed {seed}: two-fidelity stop at {two[-1]['points']} points, full-size only at "
                  f"{one[-1]['points']}", flush=True)
            out[seed] = (two, one)
    return out


def test_two_fidelity_reaches_the_true_set_with_half_the_full_size_runs(study):
    two = {s: LINEAR.runs_to_target([(r["points"], r["set"]) for r in recs]) for s, (recs, _) in study.items()}
    one = {s: LINEAR.runs_to_target([(r["points"], r["set"]) for r in recs]) for s, (_, recs) in study.items()}
    stop = {s: (recs[-1]["points"], recs[-1]["done"], recs[-1]["check"]["matched"]) for s, (recs, _) in study.items()}
    forms = {s: recs[-1]["forms"] for s, (recs, _) in study.items()}
    print("\nseed: full-size points to the true set, two-fidelity / full-size only:", {s: (two[s], one[s]) for s in SEEDS})
    print("two-fidelity stop (points, done, check matched of 6):", stop)
    print("forms chosen at the stop:", forms)
    print(f"medians: two-fidelity {np.median(list(two.values()))}, full-size only {np.median(list(one.values()))}")
    assert sum(np.isfinite(n) for n in two.values()) >= 12
    assert np.median(list(two.values())) <= 0.5 * np.median(list(one.values()))


def test_set_check_counts_points_of_the_rounds_in_the_final_set(study):
    recs = study[0][0]
    last = recs[-1]
    runs = pd.concat([r["new"] for r in recs], ignore_index=True)
    check = last["check"]
    assert check["checked"] <= mf.CHECK_M and all(p[sequential.ROUND] >= 1 for p in check["points"])
    measured = pd.DataFrame(check["points"])
    assert check["matched"] == int(calibration(0).matches({r: measured[r] for r in TARGETS}).sum())
    assert check["passed"] == (check["checked"] == mf.CHECK_M and check["matched"] >= mf.CHECK_K)
    assert len(runs) == last["points"] and check["ci95"][0] <= check["matched"] / check["checked"] <= check["ci95"][1]


def test_resumed_rounds_give_the_same_records():
    full = two_fidelity(3)
    assert len(full) >= 3
    calls = []
    high = LINEAR.evaluator(3)

    def counting(points, r):
        calls.append(r)
        return high(points)
    state = pd.concat([r["new"] for r in full[1:3]], ignore_index=True)
    resumed = two_fidelity(3, state=state, evaluate=counting)
    assert calls == list(range(3, len(full)))          # rounds 1, 2 came from the state
    for a, b in zip(full, resumed):
        pd.testing.assert_frame_equal(a["new"], b["new"])
        assert a["set"] == b["set"] and a["forms"] == b["forms"] and a["done"] == b["done"]


def _low_gp(fn, n=40, seed=0):
    X = pd.DataFrame(np.random.default_rng(seed).uniform(*np.array(list(BOUNDS.values())).T, (n, 4)), columns=F)
    return sequential.fit_models(X, {"y": fn(X)}, CalibrationProblem(BOUNDS, {}, {"y": 0.3}, seed))["y"]


def _linear(X):
    return angles(X)["bucket_aor_deg"]


@pytest.mark.parametrize("rho, c, expected", [(1.0, -2.0, "shift"), (1.4, -9.0, "constant")])
def test_leave_one_out_picks_the_form_of_the_truth(rho, c, expected):
    """high = rho * low + c exactly (0.3 deg noise): a pure shift is the shift form, a scale the constant one."""
    low = _low_gp(_linear)
    X = pd.DataFrame(np.random.default_rng(5).uniform(*np.array(list(BOUNDS.values())).T, (8, 4)), columns=F)
    y = rho * _linear(X) + c + 0.3 * np.random.default_rng(6).standard_normal(8)
    fitted, table = model.fit(low, X, y, noise_sd=0.3)
    print(table)
    assert fitted.form == expected and abs(fitted.rho - rho) < 0.1
    test = pd.DataFrame(np.random.default_rng(7).uniform(*np.array(list(BOUNDS.values())).T, (200, 4)), columns=F)
    mean, sd = fitted.predict(test, return_std=True)
    z = (mean - (rho * _linear(test) + c)) / sd
    assert np.sqrt(np.mean(z ** 2)) < 2.0                              # its sd is not overconfident


def test_too_few_runs_fall_back_to_an_untested_shift():
    low = _low_gp(_linear)
    X = pd.DataFrame([TABLE2])
    fitted, table = model.fit(low, X, [25.0], noise_sd=1.0)
    assert fitted.form == "shift" and table["loo_rmse"].isna().all()
    assert fitted.predict(X)[0] == pytest.approx(25.0)
    with pytest.raises(ValueError, match="at least one"):
        model.fit(low, X.iloc[:0], [], noise_sd=1.0)
