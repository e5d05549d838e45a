"""Run from the project folder: .venv/bin/python3 reference/calibrate_vs_lhs/quick_s2/set_check/draw.py
Points drawn from each design's calibrated set on the quick rigs (2-sphere), to be run on both rigs: does a
set's point reproduce the lab angles as run? The sets are those ./study calibrate's versus_lhs compares
(doe.sequential.set_size: GP surrogates, calibrate/seed_sd.json, GP and sample seed 20190101) from the
27-point LHS and from the calibration's 13 points, N points each (2 N from the calibration's in a second
draw), and N from the LHS's set with the GPs' CV discrepancy added; uniform over each set (the first of its
kept sample, which is uniform), rounded as the design tables round. Writes points.csv here."""
import glob, json, sys
from pathlib import Path
import pandas as pd
ROOT = Path(__file__).resolve().parents[4]
sys.path.insert(0, str(ROOT))
from core import config
from core.names import FACTORS
from doe import calibrate, sequential
from doe.design import DECIMALS
from postproc import surrogates
from postproc.calibrated_set import calibrated_set
HERE = Path(__file__).resolve().parent
R = HERE.parent
N = 4


def points(folder, pattern):
    """DataFrame of the factors and both angles of the runs folder/bucket_<pattern> and their anchor twins."""
    rows = []
    for b in sorted(glob.glob(f"{R}/{folder}/runs/bucket_s2_{pattern}")):
        p = json.load(open(f"{b}/params.json"))["params"]
        rows.append({**{f: p[f] for f in FACTORS}, "bucket_aor_deg": json.load(open(f"{b}/result.json"))["aor_deg"],
                     "anchor_aor_deg": json.load(open(f"{b.replace('/bucket_', '/anchor_')}/result.json"))["aor_deg"]})
    return pd.DataFrame(rows)


cfg = config.load()
seed = cfg["doe"]["seed"]
bounds = {f: tuple(cfg["doe"]["bounds"][f]) for f in FACTORS}
targets = calibrate.targets(cfg)
sds = json.load(open(R / "calibrate" / "seed_sd.json"))["sd"]
rows = []
# (name, design, discrepancy, points): the second draw (2026-12-19 23:30 UTC) added calibrate13's next 4 points
# and lhs27_cv: the LHS-27's set with each GP's 5-fold CV discrepancy added (as ./study analyze's sets)
for name, d, discrepancy, n in (("lhs27", points("lhs27", "p*"), False, N), ("calibrate13", points("calibrate", "r*"), False, 2 * N),
                                ("lhs27_cv", points("lhs27", "p*"), True, N)):
    X, Y = d[list(FACTORS)], {r: d[r].to_numpy() for r in targets}
    models = sequential._models(X, Y, bounds, seed, sds)
    for r, m in models.items():
        if discrepancy:
            m.discrepancy_sd = surrogates.discrepancy_sd(*surrogates.cv_predictions("gp", X, Y[r], 5, seed, bounds, sds[r]), sds[r])
    kept = calibrated_set(models, targets, sds, bounds, k=sequential.K, seed=seed)["accepted"]
    print(f"{name}: {len(d)} points, set {len(kept)} of 20000 sampled")
    for i, row in kept.head(n).iterrows():
        rows.append({"design": name, "point": f"{name}_{i}", **{f: round(row[f], DECIMALS) for f in FACTORS},
                     **{c: row[c] for c in kept.columns if c.startswith(("pred_", "sd_"))}})
out = pd.DataFrame(rows)
out.to_csv(HERE / "points.csv", index=False)
print(out.round(4).to_string(index=False))
