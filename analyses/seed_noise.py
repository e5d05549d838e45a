"""Seed-to-seed scatter of the quick rigs' angles (2-sphere) across the box, per test: at each LHS-27 point
with more seeds in replicates/runs/ (seeds 20190102 and 20190103) beside its seed-20190101 run (lhs27/runs),
and at the centre (the LHS's c1-c3): mean and sd per point [deg], the pooled sd with its 95 % interval, and
Bartlett's and Levene's tests of equal variances (scipy.stats). The pooled sd is [profiles.quick.sequential]
seed_sd_deg.

    python3 -m analyses.seed_noise [--config PATH] [--out FILE]
"""
import numpy as np
from scipy import stats

from analyses.common import CALIBRATE_VS_LHS, angle, comparison, main_of, runs
from core.names import TESTS

OUT = CALIBRATE_VS_LHS / "replicates" / "seed_noise.txt"


def groups(cfg, test):
    """{point: [aor_deg of each seed]} of `test`: "centre" (the LHS's c1-c3) and each replicated LHS point."""
    top = comparison(cfg)
    out = {"centre": [angle(d) for d in runs(cfg, top / "lhs27" / "runs" / f"{test}_s2_c*")]}
    for d in runs(cfg, top / "replicates" / "runs" / f"{test}_s2_p*_seed*"):
        point = d.name.split("_")[2]
        out.setdefault(point, [angle(top / "lhs27" / "runs" / f"{test}_s2_{point}")]).append(angle(d))
    return out


def pooled(groups):
    """(pooled sd [deg], degrees of freedom, 95 % interval (lo, hi) [deg]) of {point: [angles]}."""
    dof = sum(len(v) - 1 for v in groups.values())
    sd = float(np.sqrt(sum((len(v) - 1) * np.var(v, ddof=1) for v in groups.values()) / dof))
    lo, hi = sd * np.sqrt(dof / stats.chi2.ppf([0.975, 0.025], dof))
    return sd, dof, (float(lo), float(hi))


def report(cfg):
    """The analysis' text (module doc)."""
    lines = []
    for test in TESTS:
        g = groups(cfg, test)
        lines.append(test)
        lines += [f"  {point:7s} n {len(v)}  " + " / ".join(f"{x:.2f}" for x in v)
                  + f"  mean {np.mean(v):.2f}  sd {np.std(v, ddof=1):.2f}" for point, v in g.items()]
        sd, dof, (lo, hi) = pooled(g)
        lines.append(f"  pooled sd {sd:.2f} deg ({dof} df; 95 % interval {lo:.2f}-{hi:.2f}); centre alone "
                     f"{np.std(g['centre'], ddof=1):.2f} (2 df)")
        lines.append(f"  equal variances: Bartlett p {stats.bartlett(*g.values()).pvalue:.2f}, "
                     f"Levene p {stats.levene(*g.values()).pvalue:.2f}")
    return "\n".join(lines)


main = main_of("analyses.seed_noise", __doc__, OUT, lambda cfg, args: report(cfg))


if __name__ == "__main__":
    main()
