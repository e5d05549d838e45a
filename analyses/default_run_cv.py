"""The default run's (quick, 8 points + 3 replicates, shape 2) surrogate choice for the two angles, from
reference runs bit-identical to its own: the design points are calibrate round 0 (sample(bounds, 8, seed)),
the replicates the LHS-27's c1-c3 (same seeds). With --lhs27: the same for the 27-point LHS and its
replicates. Then the calibrated set of ./study analyze from the chosen surrogates
(postproc.calibration.calibrate's arguments), with the CV's model discrepancy and without it.

    python3 -m analyses.default_run_cv [--config PATH] [--out FILE] [--lhs27]
"""
import numpy as np
import pandas as pd

from analyses.common import CALIBRATE_VS_LHS, angle, comparison, factors, main_of, runs
from core.names import TESTS
from postproc import calibrated_set, calibration
from core.problem import CalibrationProblem, bounds as factor_bounds

OUT = CALIBRATE_VS_LHS / "default_run_cv.txt"
ANGLES = ("bucket_aor_deg", "anchor_aor_deg")


def errors(cfg, lhs27=False):
    """Rows as ./study analyze's mse.csv (shape, test, point, factors, aor_deg; mse NaN) of the design and
    its replicates."""
    top, rows = comparison(cfg), []
    for test in TESTS:
        design = f"lhs27/runs/{test}_s2_p*" if lhs27 else f"calibrate/runs/{test}_s2_r00_*"
        for d in runs(cfg, top / design) + runs(cfg, top / "lhs27" / "runs" / f"{test}_s2_c*"):
            name = d.name.split("_")[-1]
            rows.append({"shape": 2, "test": test, "point": name if name[0] in "cp" else f"p{int(name) + 1:02d}",
                         **factors(d), "aor_deg": angle(d), "mse": np.nan})
    return pd.DataFrame(rows)


def report(cfg, lhs27=False):
    """The analysis' text (module doc)."""
    e, bounds = errors(cfg, lhs27), factor_bounds(cfg)
    sd = calibration.replicate_sd(e, 2)
    models, table = calibration.surrogate_choice(cfg, calibration.response_data(e, 2), sd, bounds, ANGLES)
    t = pd.DataFrame(table)
    t["cv_over_sd"] = t.cv_rmse / t.noise_sd
    lines = [str(e.groupby("test").size().to_dict()),
             t[["response", "family", "cv_rmse", "best", "noise_sd", "cv_over_sd", "cv_within_2sd", "discrepancy_sd"]]
             .round(3).to_string(index=False)]
    lab = cfg["lab"]
    targets = {r: (lab[r], lab[r.replace("_aor_deg", "_aor_sd_deg")]) for r in ANGLES}
    for label in ("with the discrepancy", "without it"):
        cs = calibrated_set.calibrated_set(models, CalibrationProblem(bounds, targets, {r: sd[r] for r in ANGLES},
                                                                      cfg["analysis"]["seed"]), n=cfg["analysis"]["n_random"] * 4)
        lines.append(f"calibrated set {label}: {100 * cs['acceptance']:.2f} % of the box; " + "; ".join(
            f"{row.factor} [{row.lo:.3g}, {row.hi:.3g}] {row.verdict}" for row in cs["factors"].itertuples()))
        for m in models.values():
            m.discrepancy_sd = 0.0
    return "\n".join(lines)


main = main_of("analyses.default_run_cv", __doc__, OUT, lambda cfg, args: report(cfg, args.lhs27),
               [("--lhs27", "the 27-point LHS and its replicates instead")])


if __name__ == "__main__":
    main()
