"""Run from the project folder: .venv/bin/python3 reference/calibrate_vs_lhs/quick_s2/default_run_cv.py [lhs27]
The default run's (quick, 8 points + 3 replicates, shape 2) surrogate choice for the two angles,
from reference runs bit-identical to its own: the design points are calibrate round 0
(sample(bounds, 8, seed)), the replicates the LHS-27's c1-c3 (same seeds). With lhs27: the same
for the 27-point LHS and its replicates. Then the calibrated set of ./study analyze from the chosen
surrogates (postproc.calibration.calibrate's arguments), with the CV's model discrepancy and without it."""
import glob, json, sys
import numpy as np, pandas as pd
from pathlib import Path
ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT))
from core import config
from core.names import FACTORS
from postproc import calibrated_set, calibration
R = f"{Path(__file__).resolve().parent}/"
if sys.argv[1:] not in ([], ["lhs27"]):
    sys.exit(f"default_run_cv.py: unknown arguments {sys.argv[1:]} (allowed: none, or lhs27)")
rows = []
for test in ("bucket", "anchor"):
    design = f"lhs27/runs/{test}_s2_p*" if sys.argv[1:] == ["lhs27"] else f"calibrate/runs/{test}_s2_r00_*"
    for d in sorted(glob.glob(f"{R}{design}")) + sorted(glob.glob(f"{R}lhs27/runs/{test}_s2_c*")):
        p = json.load(open(d + '/params.json'))['params']; r = json.load(open(d + '/result.json'))
        name = d.rstrip('/').split('_')[-1]
        rows.append({"shape": 2, "test": test, "point": name if name[0] in "cp" else f"p{int(name) + 1:02d}",
                     **{f: p[f] for f in FACTORS}, "aor_deg": r["aor_deg"], "mse": np.nan})
errors = pd.DataFrame(rows)
print(errors.groupby("test").size().to_dict())
cfg = config.load()
bounds = {f: tuple(cfg["doe"]["bounds"][f]) for f in FACTORS}
sd = calibration.replicate_sd(errors, 2)
angles = ("bucket_aor_deg", "anchor_aor_deg")
models, table = calibration.surrogate_choice(cfg, calibration.response_data(errors, 2), sd, bounds, angles)
t = pd.DataFrame(table)
t["cv_over_sd"] = t.cv_rmse / t.noise_sd
print(t[["response", "family", "cv_rmse", "best", "noise_sd", "cv_over_sd", "cv_within_2sd", "discrepancy_sd"]].round(3)
      .to_string(index=False))
lab = cfg["lab"]
targets = {r: (lab[r], lab[r.replace("_aor_deg", "_aor_sd_deg")]) for r in angles}
for label in ("with the discrepancy", "without it"):
    cs = calibrated_set.calibrated_set(models, targets, {r: sd[r] for r in angles}, bounds,
                                       n=cfg["analysis"]["n_random"] * 4, seed=cfg["analysis"]["seed"])
    print(f"calibrated set {label}: {100 * cs['acceptance']:.2f} % of the box; " + "; ".join(
        f"{row.factor} [{row.lo:.3g}, {row.hi:.3g}] {row.verdict}" for row in cs["factors"].itertuples()))
    for m in models.values():
        m.discrepancy_sd = 0.0
