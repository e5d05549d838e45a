"""Run from the project folder: .venv/bin/python3 reference/calibrate_vs_lhs/quick_s2/set_check/check.py
The runs at the points of points.csv (draw.py; runs/<test>_<point>/result.json): per point the measured
angles against the lab band of the calibrated set (lab +- 2 sqrt(lab sd^2 + seed sd^2), seed sd of
calibrate/seed_sd.json) and against the set's GP prediction (z = (run - mean) / sqrt(sd of the mean^2 + seed
sd^2), one new run); per design, how many of its points match both bands as run. Writes nothing."""
import json
from pathlib import Path
import numpy as np
import pandas as pd
import sys
ROOT = Path(__file__).resolve().parents[4]
sys.path.insert(0, str(ROOT))
from core import config
from doe import calibrate, sequential
HERE = Path(__file__).resolve().parent
cfg = config.load()
targets = calibrate.targets(cfg)
sds = json.load(open(HERE.parent / "calibrate" / "seed_sd.json"))["sd"]
half = {r: sequential.K * np.hypot(targets[r][1], sds[r]) for r in targets}
points = pd.read_csv(HERE / "points.csv")
rows = []
for _, p in points.iterrows():
    row = {"design": p.design, "point": p.point}
    for r in targets:
        result = HERE / "runs" / f"{r.split('_')[0]}_{p.point}" / "result.json"
        run = json.load(open(result))["aor_deg"] if result.is_file() else np.nan
        row[r] = run
        row[f"z_{r.split('_')[0]}"] = (run - p[f"pred_{r}"]) / np.hypot(p[f"sd_{r}"], sds[r])
        row[f"in_{r.split('_')[0]}"] = abs(run - targets[r][0]) <= half[r]
    rows.append(row)
table = pd.DataFrame(rows)
table["both"] = table.in_bucket & table.in_anchor
print("bands (lab +- 2 combined sd):", {r: f"{targets[r][0]} +- {half[r]:.2f}" for r in targets})
print(table.round(2).to_string(index=False))
done = table.dropna(subset=list(targets))
for design, t in done.groupby("design", sort=False):
    print(f"{design}: {int(t.both.sum())} of {len(t)} run points match both bands (bucket {int(t.in_bucket.sum())}, "
          f"anchor {int(t.in_anchor.sum())}); rms z bucket {np.sqrt(np.mean(t.z_bucket ** 2)):.2f}, "
          f"anchor {np.sqrt(np.mean(t.z_anchor ** 2)):.2f}")
