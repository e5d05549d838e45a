"""Run from the project folder: .venv/bin/python3 reference/calibrate_vs_lhs/quick_s2/kernels_tried.py
Other GP kernels for the two angles, tried and not kept: the 5-fold CV RMSE over the replicate sd
(bucket 1.738, anchor 5.920 deg) for six fold seeds (mean [min-max]) on the default's 8 points and on the
27-point LHS (each with the 3 centre replicates), for the project's GP (RBF), Matern kernels in its place
(nu 2.5, 1.5, 0.5; postproc.surrogates.RBF swapped here, nothing else changed), the RBF GP on log-warped
inputs (u = log(x - lo + eps (hi - lo)), eps 1, 0.3, 0.1) and stepwise."""
import glob, json, sys
from pathlib import Path
import numpy as np, pandas as pd
from sklearn.gaussian_process import kernels
ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT))
import postproc.surrogates as s
from core import config
from core.names import FACTORS
F, R = list(FACTORS), f"{Path(__file__).resolve().parent}/"
cfg = config.load()
bounds = {f: tuple(cfg["doe"]["bounds"][f]) for f in F}
SD = {"bucket": 1.738, "anchor": 5.920}


def runs(pattern, test):
    rows = []
    for d in sorted(glob.glob(R + pattern.format(t=test))) + sorted(glob.glob(R + f"lhs27/runs/{test}_s2_c*")):
        p = json.load(open(d + "/params.json"))["params"]
        rows.append({**{f: p[f] for f in F}, "y": json.load(open(d + "/result.json"))["aor_deg"]})
    return pd.DataFrame(rows)


def warped(df, eps):
    out, b = df.copy(), {}
    for f, (lo, hi) in bounds.items():
        out[f], b[f] = np.log(df[f] - lo + eps * (hi - lo)), (np.log(eps * (hi - lo)), np.log((1 + eps) * (hi - lo)))
    return out, b


def cv(family, df, b, test):
    return [s.cross_validate(family, df[F], df.y.values, 5, seed, b, SD[test]) / SD[test] for seed in range(6)]


for design, pattern in (("8 points", "calibrate/runs/{t}_s2_r00_*"), ("27 points", "lhs27/runs/{t}_s2_p*")):
    for test in SD:
        df, out = runs(pattern, test), {}
        for nu in (None, 2.5, 1.5, 0.5):
            s.RBF = kernels.RBF if nu is None else (lambda ls, b, nu=nu: kernels.Matern(ls, b, nu=nu))
            out["rbf" if nu is None else f"matern {nu}"] = cv("gp", df, bounds, test)
        s.RBF = kernels.RBF
        for eps in (1.0, 0.3, 0.1):
            out[f"log warp {eps}"] = cv("gp", *warped(df, eps), test)
        out["stepwise"] = cv("stepwise", df, bounds, test)
        print(design, test, "; ".join(f"{k} {np.mean(v):.2f} [{min(v):.2f}-{max(v):.2f}]" for k, v in out.items()))
