"""Run from the project folder: .venv/bin/python3 reference/calibrate_vs_lhs/quick_s2/replicates/seed_noise.py
Seed-to-seed scatter of the quick rigs' angles (2-sphere) across the box, per test: at each LHS-27 point with
more seeds here (runs/, seeds 20190102 and 20190103) beside its seed-20190101 run (../lhs27/runs), and at the
centre (the LHS's c1-c3): mean and sd per point, the pooled sd with its 95 % interval, and Bartlett's and
Levene's tests of equal variances (scipy.stats)."""
import glob, json
from pathlib import Path
import numpy as np
from scipy import stats
HERE = Path(__file__).resolve().parent
LHS = HERE.parent / "lhs27" / "runs"


def angle(folder):
    return json.load(open(Path(folder) / "result.json"))["aor_deg"]


for test in ("bucket", "anchor"):
    groups = {"centre": [angle(d) for d in sorted(glob.glob(f"{LHS}/{test}_s2_c*"))]}
    for d in sorted(glob.glob(f"{HERE}/runs/{test}_s2_p*_seed*")):
        point = Path(d).name.split("_")[2]
        groups.setdefault(point, [angle(LHS / f"{test}_s2_{point}")]).append(angle(d))
    print(test)
    for point, v in groups.items():
        print(f"  {point:7s} n {len(v)}  " + " / ".join(f"{x:.2f}" for x in v)
              + f"  mean {np.mean(v):.2f}  sd {np.std(v, ddof=1):.2f}")
    df = sum(len(v) - 1 for v in groups.values())
    pooled = np.sqrt(sum((len(v) - 1) * np.var(v, ddof=1) for v in groups.values()) / df)
    lo, hi = pooled * np.sqrt(df / stats.chi2.ppf([0.975, 0.025], df))
    print(f"  pooled sd {pooled:.2f} deg ({df} df; 95 % interval {lo:.2f}-{hi:.2f}); centre alone "
          f"{np.std(groups['centre'], ddof=1):.2f} (2 df)")
    print(f"  equal variances: Bartlett p {stats.bartlett(*groups.values()).pvalue:.2f}, "
          f"Levene p {stats.levene(*groups.values()).pvalue:.2f}")
