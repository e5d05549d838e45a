"""Other GP kernels for the two angles, tried and not kept: the 5-fold CV RMSE over the replicate sd (bucket
1.738, anchor 5.920 deg) for six fold seeds (mean [min-max]) on the default's 8 points and on the 27-point LHS
(each with the 3 centre replicates), for the project's GP (RBF), Matern kernels in its place (nu 2.5, 1.5, 0.5;
postproc.surrogates.RBF replaced for the while, nothing else changed), the RBF GP on log-warped inputs
(u = log(x - lo + eps (hi - lo)), eps 1, 0.3, 0.1) and stepwise.

    python3 -m analyses.kernels_tried [--config PATH] [--out FILE]
"""
from unittest import mock

import numpy as np
import pandas as pd
from sklearn.gaussian_process import kernels

from analyses.common import CALIBRATE_VS_LHS, angle, comparison, factors, main_of, runs
from core.names import FACTORS
from postproc import surrogates
from core.problem import bounds as factor_bounds

OUT = CALIBRATE_VS_LHS / "kernels_tried.txt"
SD = {"bucket": 1.738, "anchor": 5.920}   # replicate sd [deg] of the LHS-27's centre
F = list(FACTORS)


def design(cfg, pattern, test):
    """DataFrame (factors, y = aor_deg) of the runs matching `pattern` and the LHS-27's centre replicates."""
    top = comparison(cfg)
    found = runs(cfg, top / pattern.format(t=test)) + runs(cfg, top / "lhs27" / "runs" / f"{test}_s2_c*")
    return pd.DataFrame([{**factors(d), "y": angle(d)} for d in found])


def warped(bounds, df, eps):
    """(df with log-warped factors, their bounds)."""
    out, b = df.copy(), {}
    for f, (lo, hi) in bounds.items():
        out[f], b[f] = np.log(df[f] - lo + eps * (hi - lo)), (np.log(eps * (hi - lo)), np.log((1 + eps) * (hi - lo)))
    return out, b


def cv(family, df, b, test):
    """CV RMSE over the replicate sd for fold seeds 0-5."""
    return [surrogates.cross_validate(family, df[F], df.y.values, 5, seed, b, SD[test]) / SD[test] for seed in range(6)]


def matern(nu):
    """A kernel factory in RBF's place: Matern(length scales, their bounds, nu)."""
    return lambda ls, b: kernels.Matern(ls, b, nu=nu)


def report(cfg):
    """The analysis' text (module doc)."""
    bounds, lines = factor_bounds(cfg), []
    for label, pattern in (("8 points", "calibrate/runs/{t}_s2_r00_*"), ("27 points", "lhs27/runs/{t}_s2_p*")):
        for test in SD:
            df, out = design(cfg, pattern, test), {}
            out["rbf"] = cv("gp", df, bounds, test)
            for nu in (2.5, 1.5, 0.5):
                with mock.patch.object(surrogates, "RBF", matern(nu)):
                    out[f"matern {nu}"] = cv("gp", df, bounds, test)
            for eps in (1.0, 0.3, 0.1):
                out[f"log warp {eps}"] = cv("gp", *warped(bounds, df, eps), test)
            out["stepwise"] = cv("stepwise", df, bounds, test)
            lines.append(f"{label} {test} " + "; ".join(f"{k} {np.mean(v):.2f} [{min(v):.2f}-{max(v):.2f}]"
                                                        for k, v in out.items()))
    return "\n".join(lines)


main = main_of("analyses.kernels_tried", __doc__, OUT, lambda cfg, args: report(cfg))


if __name__ == "__main__":
    main()
