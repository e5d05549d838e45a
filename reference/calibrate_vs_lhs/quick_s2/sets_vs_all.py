"""Run from the project folder: .venv/bin/python3 reference/calibrate_vs_lhs/quick_s2/sets_vs_all.py
The quick rigs' calibrated sets (2-sphere; GP surrogates, seed sd of calibrate/seed_sd.json, both angles
within 2 combined sd of the lab: doe.sequential.set_size) from the 27-point LHS, from ./study calibrate's 13
points and from all 40 points, for three seeds of the GP restarts and the set's sample; the interval error
of each design's set against the all-40 set (largest distance of an interval end, share of the bound range),
then the same with each GP's cross-validated model discrepancy added, and the calibration's rounds replayed
with it (set per round, stop rule);
the runs that match both bands as measured; and each design's GP surrogates tested on the other design's runs
(hold-out: RMSE, share of |z| > 2 with z the error over the predictive sd of one run, and the set's verdict
against the measured one at those runs)."""
import glob, json, sys
from pathlib import Path
import numpy as np, pandas as pd
ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT))
from core import config
from core.names import FACTORS
from doe import calibrate, sequential
from postproc import surrogates
R = Path(__file__).resolve().parent


def points(folder, pattern):
    """DataFrame of the factors and both angles of the runs folder/bucket_<pattern> and their anchor twins."""
    rows = []
    for b in sorted(glob.glob(f"{R}/{folder}/runs/bucket_s2_{pattern}")):
        p = json.load(open(f"{b}/params.json"))["params"]
        a = b.replace("/bucket_", "/anchor_")
        rows.append({"run": b.split("_s2_")[1], **{f: p[f] for f in FACTORS},
                     "bucket_aor_deg": json.load(open(f"{b}/result.json"))["aor_deg"],
                     "anchor_aor_deg": json.load(open(f"{a}/result.json"))["aor_deg"]})
    return pd.DataFrame(rows)


cfg = config.load()
bounds = {f: tuple(cfg["doe"]["bounds"][f]) for f in FACTORS}
targets = calibrate.targets(cfg)
sds = json.load(open(R / "calibrate" / "seed_sd.json"))["sd"]
designs = {"LHS-27": points("lhs27", "p*"), "calibrate-13": points("calibrate", "r*")}
designs["all 40"] = pd.concat(designs.values(), ignore_index=True)
print({n: len(d) for n, d in designs.items()})


def set_of(d, seed, discrepancy=False):
    """sequential.set_size of design d; with discrepancy, each GP with its 5-fold CV discrepancy_sd added
    (as ./study analyze does for its chosen surrogates; ./study calibrate does not)."""
    X, Y = d[list(FACTORS)], {r: d[r].to_numpy() for r in targets}
    models = sequential._models(X, Y, bounds, seed, sds)
    for r, m in models.items():
        if discrepancy:
            m.discrepancy_sd = surrogates.discrepancy_sd(*surrogates.cv_predictions("gp", X, Y[r], 5, seed, bounds, sds[r]), sds[r])
    return sequential._set_size(models, targets, sds, bounds, seed)


def error(s, ref):
    return max(max(abs(s["lo"][f] - ref["lo"][f]), abs(s["hi"][f] - ref["hi"][f])) / (bounds[f][1] - bounds[f][0])
               for f in FACTORS)


half = {r: sequential.K * np.hypot(targets[r][1], sds[r]) for r in targets}
both = designs["all 40"][np.all([abs(designs["all 40"][r] - targets[r][0]) <= half[r] for r in targets], axis=0)]
for discrepancy in (False, True):
    if discrepancy:
        print("the same with each GP's cross-validated model discrepancy added (postproc.surrogates.discrepancy_sd)")
    for seed in (cfg["doe"]["seed"], 1, 2):
        sets = {n: set_of(d, seed, discrepancy) for n, d in designs.items()}
        print(f"seed {seed}")
        for n, s in sets.items():
            print(f"  {n:12s} {100 * s['acceptance']:6.3f} % of the box; error vs all 40 {error(s, sets['all 40']):.3f}; "
                  + " ".join(f"{f} [{s['lo'][f]:.3g}, {s['hi'][f]:.3g}]" for f in FACTORS))
print("bands (lab +- 2 combined sd):", {r: f"{targets[r][0]} +- {half[r]:.2f}" for r in targets})
print("runs within both bands as measured:")
print(both.round(3).to_string(index=False))
print("hold-out: each design's surrogates (GP seed 20190101) at the other design's runs")
for a, b in (("LHS-27", "calibrate-13"), ("calibrate-13", "LHS-27")):
    A, B = designs[a], designs[b]
    models = sequential._models(A[list(FACTORS)], {r: A[r].to_numpy() for r in targets}, bounds, cfg["doe"]["seed"], sds)
    fits = []
    for r, m in models.items():
        mu, sd = m.predict(B[list(FACTORS)], return_std=True, noise=True)
        fits.append(f"{r} RMSE {np.sqrt(np.mean((B[r] - mu) ** 2)):.2f} deg, |z| > 2 at {np.mean(abs(B[r] - mu) > 2 * sd):.2f}")
    kept = sequential.z_max(models, B[list(FACTORS)], targets, sds) <= sequential.K
    measured = np.all([abs(B[r] - targets[r][0]) <= half[r] for r in targets], axis=0)
    print(f"  {a} on {b}'s {len(B)} runs: " + "; ".join(fits)
          + f"; its set keeps {kept.sum()} of them, {measured.sum()} match both bands as measured, "
          f"verdicts agree at {np.mean(kept == measured):.2f}, matching runs kept {int((kept & measured).sum())}")
print("the calibration's rounds replayed with the discrepancy (round r: its first 8 + r points, round_seed)")
history = []
for r in range(len(designs["calibrate-13"]) - 7):
    s = set_of(designs["calibrate-13"].iloc[:8 + r], sequential.round_seed(cfg["doe"]["seed"], r), True)
    print(f"  round {r}: {8 + r} points, {100 * s['acceptance']:.2f} % of the box, converged "
          f"{sequential.converged([*history, s])}")
    history.append(s)
