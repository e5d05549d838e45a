"""Sequential calibration: runs to the true calibrated set against the 27-point LHS, resuming, stop rule."""
import numpy as np
import pandas as pd
import pytest

from core.problem import K, CalibrationProblem
from doe import sequential
from doe.design import sample

BOUNDS = {"cc_stat": (0.1, 0.55), "cc_roll": (0.0, 0.1), "ca_stat": (0.1, 0.55), "ca_roll": (0.0, 0.1)}  # config
F = list(BOUNDS)
LO, HI = np.array(list(BOUNDS.values())).T
TARGETS = {"bucket_aor_deg": (21.1, 1.5), "anchor_aor_deg": (29.8, 3.5)}  # lab (mean, sd), deg
# the synthetic noise, deg: the quick rigs' seed sd, pooled over low corner, Table 2 and high corner
# (reference/rig_check/quick_s2/rig_check.json: bucket 1.38, anchor 3.04)
SEED_SD = {"bucket_aor_deg": 1.4, "anchor_aor_deg": 3.0}


def calibration(seed):
    return CalibrationProblem(BOUNDS, TARGETS, SEED_SD, seed)
SEEDS = range(16)
CORNER_SEEDS = range(8)
N_INIT, Q, BUDGET = 8, 2, 20       # ./study calibrate's default start, batches of 2 (a 2-core machine)
LHS_SIZES = (8, 10, 12, 14, 18, 22, 27)  # one-shot designs, 27 = the paper's
# "within noise": every per-factor interval end within 15% of the bound range of the true one, about
# the shift of the bucket band edge along cc_stat by one replicate sd (1.4 deg / (25 deg * 0.45) = 0.12)
TOL = 0.15


def angles(X):
    """Noise-free bucket and anchor angles of repose (deg): rising with friction, anchor mostly corn-corn."""
    x = X[F].to_numpy()
    return {"bucket_aor_deg": 12 + 25 * x[:, 0] + 80 * x[:, 1] + 15 * x[:, 2],
            "anchor_aor_deg": 14 + 30 * x[:, 0] + 120 * x[:, 1] + 2 * x[:, 2]}


def corner_angles(X):
    """angles raised by 5 (bucket) and 6 deg (anchor): the lab angles are matched only in the box's
    low corner (true set 2 % of the box, cc_stat < 0.22, cc_roll < 0.04), as on the quick rigs, whose
    8-point start measured 27.7-37.0 deg against the lab's 21.1 (reference/calibrate_vs_lhs/quick_s2)."""
    return {r: y + {"bucket_aor_deg": 5.0, "anchor_aor_deg": 6.0}[r] for r, y in angles(X).items()}


UNIFORM = pd.DataFrame(np.random.default_rng(0).uniform(LO, HI, (100000, 4)), columns=F)


class Problem:
    """A synthetic calibration: noise-free angles(X) -> {response: (n,)}, the seed noise SEED_SD."""

    def __init__(self, angles_):
        self.angles = angles_
        self.true_lo, self.true_hi = np.percentile(UNIFORM[self.in_true_set(UNIFORM)], [2.5, 97.5], axis=0)

    def evaluator(self, seed):
        """evaluate(points) of noisy angles; a point's noise is fixed by its factor values and the seed,
        so running it again gives the same result (like a YADE run of the same parameters)."""
        def evaluate(points):
            keys = np.round(points[F].to_numpy() * 1e9).astype(np.int64)
            z = np.array([np.random.default_rng([seed, *k]).standard_normal(2) for k in keys])
            return {r: y + SEED_SD[r] * z[:, i] for i, (r, y) in enumerate(self.angles(points).items())}
        return evaluate

    def in_true_set(self, X):
        """True where the noise-free angles match both targets within k = 2 combined sd."""
        return np.all([np.abs(y - TARGETS[r][0]) <= K * np.hypot(TARGETS[r][1], SEED_SD[r])
                       for r, y in self.angles(X).items()], axis=0)

    def interval_error(self, size):
        """Largest distance of a predicted interval end from the true one (as calibrated_set's, the
        2.5 / 97.5 percentiles), fraction of the bound range."""
        return max(max(abs(size["lo"][f] - self.true_lo[i]), abs(size["hi"][f] - self.true_hi[i])) / (HI[i] - LO[i])
                   for i, f in enumerate(F))

    def runs_to_target(self, pairs):
        """Fewest runs n of (runs, set_size) pairs such that the sets at n and at every larger n are within
        TOL of the true one (inf: not even the last): "from then on", as one lucky set is no calibration."""
        ok = [(n, self.interval_error(size) <= TOL) for n, size in sorted(pairs, key=lambda pair: pair[0])]
        return min((n for i, (n, _) in enumerate(ok) if all(good for _, good in ok[i:])), default=np.inf)

    def rounds(self, seed):
        return sequential.run_rounds(self.evaluator(seed), calibration(seed), N_INIT, Q, BUDGET)

    def lhs_set(self, n, seed):
        X = sample(BOUNDS, n, seed)[F]
        return sequential.set_size(X, self.evaluator(seed)(X), calibration(seed))


LINEAR, CORNER = Problem(angles), Problem(corner_angles)
evaluator = LINEAR.evaluator


@pytest.fixture(scope="module")
def study():
    """Per seed: the sequential records and the LHS sets of LHS_SIZES."""
    return {seed: (LINEAR.rounds(seed), {n: LINEAR.lhs_set(n, seed) for n in LHS_SIZES}) for seed in SEEDS}


def test_runs_to_true_set_sequential_vs_lhs(study):
    seq = {s: LINEAR.runs_to_target([(rec["points"], rec["set"]) for rec in recs]) for s, (recs, _) in study.items()}
    lhs = {s: LINEAR.runs_to_target(sets.items()) for s, (_, sets) in study.items()}
    used = {s: recs[-1]["points"] for s, (recs, _) in study.items()}
    final = {s: (LINEAR.interval_error(recs[-1]["set"]), LINEAR.interval_error(sets[27])) for s, (recs, sets) in study.items()}
    print("\nseed: runs to target sequential / LHS, runs at the stop, final error sequential / LHS-27:",
          {s: (seq[s], lhs[s], used[s], *np.round(final[s], 3)) for s in SEEDS})
    # measured, 16 seeds (runs to target, sequential / LHS): median 10 / 16; within 13 runs, half the
    # 27-point LHS: 12 of 16 seeds sequential, 1 of 16 LHS; never within TOL: 1 sequential (seed 10,
    # stopped at 14 runs with the set off), 3 LHS. At its stop (median 16 runs) the sequential set is
    # as close to the true one as the LHS-27's: median interval error 0.096 vs 0.100. Batch distances
    # weighted by the GPs' fitted length scales instead of the mean slopes (sequential._relevance):
    # the same 12 of 16, error 0.092, stop at 18; without the GP noise floor: 10 of 16, error 0.108.
    # Each round's GPs with their 5-fold CV discrepancy (surrogates.discrepancy_sd) added to their sd:
    # 6 of 16 within half the LHS, median final error 0.10 but 0.18-0.32 in 6 seeds; with
    # the discrepancy only where a 5 % chi-square test rejects the GP's sd, 5 of 16 (likely: CV on 8-14 runs
    # tests models fitted to 80 % of them, which miss by more than the full fit; 2026-12-19).
    half = 27 // 2
    assert sum(n <= half for n in seq.values()) >= len(SEEDS) / 2
    assert sum(n <= half for n in lhs.values()) <= len(SEEDS) / 4
    assert np.median(list(seq.values())) <= np.median(list(lhs.values()))
    assert np.median(list(used.values())) < 27
    assert np.median([f[0] for f in final.values()]) <= 1.1 * np.median([f[1] for f in final.values()])


def test_best_match_run_is_inside_true_set(study):
    inside = {s: [bool(LINEAR.in_true_set(pd.DataFrame([rec["best"]]))[0]) for rec in recs] for s, (recs, _) in study.items()}
    print("\nbest-match run inside the true set, per round:", inside)
    # measured: inside at the last round in 15 of 16 seeds, already at round 0 (the 8-run LHS) in 13 of
    # 16: the true set is 18% of the box, so this target is weak here; the best run's noise-free angles
    # are up to 1.5 combined sd off the lab means (the acquisition runs the set's edges, not its centre)
    assert sum(rounds[-1] for rounds in inside.values()) >= len(SEEDS) - 2
    assert sum(rounds[0] for rounds in inside.values()) >= len(SEEDS) / 2


def test_true_set_in_a_corner_is_found():
    """The quick rigs' case: the lab bucket angle below nearly all of the box; the rounds must find
    the small set in the corner and not call it empty."""
    recs = {s: CORNER.rounds(s) for s in CORNER_SEEDS}
    seq = {s: CORNER.runs_to_target([(rec["points"], rec["set"]) for rec in r]) for s, r in recs.items()}
    final = {s: CORNER.interval_error(r[-1]["set"]) for s, r in recs.items()}
    lhs = {s: CORNER.interval_error(CORNER.lhs_set(27, s)) for s in CORNER_SEEDS}
    print("\ncorner, seed: runs to target, runs at the stop, final error sequential / LHS-27:",
          {s: (seq[s], recs[s][-1]["points"], round(final[s], 3), round(lhs[s], 3)) for s in CORNER_SEEDS})
    # measured, 8 seeds: within TOL of the true set by the budget in 7 (median 17 runs, seed 6 never),
    # median interval error at the stop 0.071 vs the 27-point LHS's 0.162. With batch distances
    # weighted by the fitted length scales (stop 20's rule): 5 of 8, error 0.106. A linear trend in the
    # GPs (ConstantKernel * DotProduct, slope prior sd 3 y-sd per bound range) did worse, 3 of 8, 0.23:
    # its slope uncertainty widens the set's tolerance in the corner.
    # With the rounds' CV discrepancy (see above): 5 of 8 (chi-square-tested: 4 of 8).
    assert all(np.isfinite(final[s]) for s in CORNER_SEEDS)  # never an empty set at the stop
    assert sum(n <= BUDGET for n in seq.values()) >= len(CORNER_SEEDS) - 2
    assert np.median(list(final.values())) <= np.median(list(lhs.values()))


def test_resumed_run_gives_the_same_records():
    args = (calibration(5), 8, 3, 17)
    full = sequential.run_rounds(evaluator(5), *args)
    calls = []

    def counting(points):
        calls.append(len(points))
        return evaluator(5)(points)

    state = pd.concat([rec["new"] for rec in full[:2]], ignore_index=True)
    resumed = sequential.run_rounds(counting, *args, state=state)
    assert len(full) == len(resumed) >= 3
    assert sum(calls) == sum(len(rec["new"]) for rec in full[2:])  # the state's rounds are not run again
    for a, b in zip(full, resumed):
        pd.testing.assert_frame_equal(a["new"], b["new"])
        assert {k: v for k, v in a.items() if k != "new"} == {k: v for k, v in b.items() if k != "new"}


def test_state_with_a_missing_round_is_refused():
    state = pd.DataFrame({**{f: [0.2] for f in F}, **{r: [25.0] for r in TARGETS}, sequential.ROUND: [1]})
    with pytest.raises(ValueError, match="without gaps"):
        sequential.run_rounds(evaluator(0), calibration(0), 8, 3, 17, state=state)


def test_propose_spreads_a_batch_away_from_the_runs():
    X = sample(BOUNDS, 10, 1)[F]
    Y = evaluator(1)(X)
    new = sequential.propose(X, Y, calibration(2), q=5)
    assert list(new.columns) == F and len(new) == 5
    assert ((new >= LO) & (new <= HI)).all().all()
    pd.testing.assert_frame_equal(new, sequential.propose(X, Y, calibration(2), q=5))
    w = sequential._relevance(sequential.fit_models(X, Y, calibration(2)), X, BOUNDS)  # the distance propose spreads by
    unit = (new.to_numpy() - LO) / (HI - LO) * w
    others = np.vstack([unit, (X.to_numpy() - LO) / (HI - LO) * w])
    dist = np.linalg.norm(unit[:, None] - others[None], axis=2)
    assert (np.sort(dist, axis=1)[:, 1] > sequential.RADIUS).all()  # [:, 0] is the point itself


def interval_set(lo, hi):
    return {"lo": dict(zip(F, lo)), "hi": dict(zip(F, hi))}


@pytest.mark.parametrize("history, patience, expected", [
    ([(0.2, 0.5), (0.2, 0.5)], 2, False),                          # fewer than patience + 1 sets
    ([(0.0, 1.0), (0.2, 0.5), (0.21, 0.5), (0.21, 0.52)], 2, True),  # moves 0.03, 0.07 of the width
    ([(0.2, 0.5), (0.2, 0.5), (0.2, 0.6), (0.2, 0.6)], 2, False),  # width +33% one round back
    ([(0.2, 0.5), (0.2, 0.5), (0.2, 0.6), (0.2, 0.6)], 1, True),   # ... outside a patience of 1
    ([(0.2, 0.5), (0.2, 0.5), (0.25, 0.55)], 2, False),            # same width, shifted by 1/6 of it
    ([(0.2, 0.5), (np.nan, np.nan), (0.2, 0.5)], 2, False),        # an empty set in between
])
def test_converged(history, patience, expected):
    sets = [interval_set([lo] + [0.0] * 3, [hi] + [1.0] * 3) for lo, hi in history]
    assert sequential.converged(sets, rel_tol=0.1, patience=patience) is expected


def test_a_crowded_box_halves_the_batch_radius_instead_of_failing():
    """Few relevant factors shrink the weighted distances until no candidate is RADIUS from the
    runs (a 6-run start with q = 4 raised here before); the batch rule then halves the radius."""
    cand = np.random.default_rng(0).uniform(0.0, 0.2, (500, 2))
    picked = sequential._spread(cand[:, 0], cand, np.array([[0.1, 0.1]]), 3, sequential.RADIUS)
    assert len(set(picked)) == 3
    dist = np.linalg.norm(cand[picked][:, None] - cand[picked][None], axis=2)
    assert dist[np.triu_indices(3, 1)].min() > sequential.RADIUS / 8
    with pytest.raises(ValueError, match="no room"):
        sequential._spread(np.ones(2), np.zeros((2, 2)), np.zeros((1, 2)), 2, sequential.RADIUS)
