"""The runs at the points of set_check/points.csv (analyses.set_draw; set_check/runs/<test>_<point>/): per point
the measured angles [deg] against the lab band of the calibrated set (lab +- 2 sqrt(lab sd^2 + seed sd^2), seed
sd of calibrate/seed_sd.json) and against the set's GP prediction (z = (run - mean) / sqrt(sd of the mean^2 +
seed sd^2), one new run); per design, how many of its points match both bands as run.

    python3 -m analyses.set_check [--config PATH] [--out FILE]
"""
import numpy as np
import pandas as pd

from analyses.common import CALIBRATE_VS_LHS, angle, comparison, half_bands, main_of, runs, seed_sd
from core.problem import targets as lab_targets

OUT = CALIBRATE_VS_LHS / "set_check" / "check.txt"


def table(cfg):
    """(DataFrame: design, point, per response the run's angle, z and in-band flag, both; the bands)."""
    targets, sds = lab_targets(cfg), seed_sd(cfg)
    half = half_bands(targets, sds)
    top = comparison(cfg) / "set_check"
    rows = []
    for _, p in pd.read_csv(top / "points.csv").iterrows():
        row = {"design": p.design, "point": p.point}
        for r in targets:
            test = r.split("_")[0]
            found = runs(cfg, top / "runs" / f"{test}_{p.point}")
            run = angle(found[0]) if found else np.nan
            row[r] = run
            row[f"z_{test}"] = (run - p[f"pred_{r}"]) / np.hypot(p[f"sd_{r}"], sds[r])
            row[f"in_{test}"] = abs(run - targets[r][0]) <= half[r]
        rows.append(row)
    out = pd.DataFrame(rows)
    out["both"] = out.in_bucket & out.in_anchor
    return out, {r: f"{targets[r][0]} +- {half[r]:.2f}" for r in targets}


def report(cfg):
    """The analysis' text (module doc)."""
    t, bands = table(cfg)
    lines = [f"bands (lab +- 2 combined sd): {bands}", t.round(2).to_string(index=False)]
    for design, d in t.dropna(subset=list(bands)).groupby("design", sort=False):
        lines.append(f"{design}: {int(d.both.sum())} of {len(d)} run points match both bands (bucket "
                     f"{int(d.in_bucket.sum())}, anchor {int(d.in_anchor.sum())}); rms z bucket "
                     f"{np.sqrt(np.mean(d.z_bucket ** 2)):.2f}, anchor {np.sqrt(np.mean(d.z_anchor ** 2)):.2f}")
    return "\n".join(lines)


main = main_of("analyses.set_check", __doc__, OUT, lambda cfg, args: report(cfg))


if __name__ == "__main__":
    main()
