"""Points drawn from each design's calibrated set on the quick rigs (2-sphere), to be run on both rigs: does a
set's point reproduce the lab angles as run? The sets are those ./study calibrate's versus_lhs compares (GP
surrogates, calibrate/seed_sd.json, GP and sample seed doe.seed) from the 27-point LHS and from the
calibration's 13 points, N points each (2 N from the calibration's: a second draw added its next N), and N from
the LHS's set with the GPs' CV discrepancy added (as ./study analyze's sets); uniform over each set (the first
of its kept sample, which is uniform), rounded as the design tables round. Writes set_check/points.csv beside
--out (analyses.set_check reads it).

    python3 -m analyses.set_draw [--config PATH] [--out FILE]
"""
import pandas as pd

from analyses.common import CALIBRATE_VS_LHS, gp_models, main_of, paired, problem, seed_sd
from core.names import FACTORS
from doe.design import DECIMALS
from postproc.calibrated_set import calibrated_set

OUT = CALIBRATE_VS_LHS / "set_check" / "draw.txt"
N = 4


def draw(cfg):
    """(points DataFrame: design, point, factors, pred_<r>, sd_<r>; one line per design: its set's size)."""
    seed, sds = cfg["doe"]["seed"], seed_sd(cfg)
    rows, lines = [], []
    for name, (folder, pattern), discrepancy, n in (("lhs27", ("lhs27", "p*"), False, N),
                                                    ("calibrate13", ("calibrate", "r*"), False, 2 * N),
                                                    ("lhs27_cv", ("lhs27", "p*"), True, N)):
        design = paired(cfg, folder, pattern)
        models = gp_models(cfg, design, seed, sds, discrepancy)
        kept = calibrated_set(models, problem(cfg, sds, seed))["accepted"]
        lines.append(f"{name}: {len(design)} points, set {len(kept)} of 20000 sampled")
        for i, row in kept.head(n).iterrows():
            rows.append({"design": name, "point": f"{name}_{i}", **{f: round(row[f], DECIMALS) for f in FACTORS},
                         **{c: row[c] for c in kept.columns if c.startswith(("pred_", "sd_"))}})
    return pd.DataFrame(rows), lines


def report(cfg, out):
    """The drawn points (draw) written to points.csv beside `out` (--out); the analysis' text."""
    points, lines = draw(cfg)
    out.parent.mkdir(parents=True, exist_ok=True)
    points.to_csv(out.with_name("points.csv"), index=False)
    return "\n".join([*lines, points.round(4).to_string(index=False)])


main = main_of("analyses.set_draw", __doc__, OUT, lambda cfg, args: report(cfg, args.out))


if __name__ == "__main__":
    main()
