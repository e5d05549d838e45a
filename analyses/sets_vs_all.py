"""The quick rigs' calibrated sets (2-sphere; GP surrogates, seed sd of calibrate/seed_sd.json, both angles
within 2 combined sd of the lab: doe.sequential.set_size) from the 27-point LHS, from ./study calibrate's 13
points and from all 40 points, for three seeds of the GP restarts and the set's sample; the interval error of
each design's set against the all-40 set (largest distance of an interval end, share of the bound range), then
the same with each GP's cross-validated model discrepancy added, and the calibration's rounds replayed with it
(set per round, stop rule); the runs that match both bands as measured; and each design's GP surrogates tested
on the other design's runs (hold-out: RMSE, share of |z| > 2 with z the error over the predictive sd of one
run, and the set's verdict against the measured one at those runs).

    python3 -m analyses.sets_vs_all [--config PATH] [--out FILE]
"""
import numpy as np
import pandas as pd

from analyses.common import CALIBRATE_VS_LHS, gp_models, half_bands, main_of, paired, problem, seed_sd
from core.names import FACTORS
from core.problem import K, bounds as factor_bounds, targets as lab_targets
from doe import sequential

OUT = CALIBRATE_VS_LHS / "sets_vs_all.txt"


def set_of(cfg, design, seed, sds, discrepancy=False):
    """doe.sequential's set size of `design` (gp_models)."""
    models = gp_models(cfg, design, seed, sds, discrepancy)
    return sequential.models_set_size(models, problem(cfg, sds, seed))


def error(bounds, s, ref):
    """Largest distance of an interval end of set s from set ref, as a share of the factor's bound range."""
    return max(max(abs(s["lo"][f] - ref["lo"][f]), abs(s["hi"][f] - ref["hi"][f])) / (bounds[f][1] - bounds[f][0])
               for f in FACTORS)


def holdout(cfg, a, b, sds, half):
    """One line: the surrogates of design a (GP seed doe.seed) at design b's runs (module doc)."""
    targets = lab_targets(cfg)
    models = gp_models(cfg, a, cfg["doe"]["seed"], sds)
    fits = []
    for r, m in models.items():
        mu, sd = m.predict(b[list(FACTORS)], return_std=True, noise=True)
        fits.append(f"{r} RMSE {np.sqrt(np.mean((b[r] - mu) ** 2)):.2f} deg, |z| > 2 at {np.mean(abs(b[r] - mu) > 2 * sd):.2f}")
    kept = sequential.z_max(models, b[list(FACTORS)], problem(cfg, sds)) <= K
    measured = np.all([abs(b[r] - targets[r][0]) <= half[r] for r in targets], axis=0)
    return ("; ".join(fits) + f"; its set keeps {kept.sum()} of them, {measured.sum()} match both bands as measured, "
            f"verdicts agree at {np.mean(kept == measured):.2f}, matching runs kept {int((kept & measured).sum())}")


def report(cfg):
    """The analysis' text (module doc)."""
    bounds, targets, sds = factor_bounds(cfg), lab_targets(cfg), seed_sd(cfg)
    half = half_bands(targets, sds)
    designs = {"LHS-27": paired(cfg, "lhs27", "p*"), "calibrate-13": paired(cfg, "calibrate", "r*")}
    designs["all 40"] = pd.concat(designs.values(), ignore_index=True)
    lines = [str({n: len(d) for n, d in designs.items()})]
    for discrepancy in (False, True):
        if discrepancy:
            lines.append("the same with each GP's cross-validated model discrepancy added (postproc.surrogates.discrepancy_sd)")
        for seed in (cfg["doe"]["seed"], 1, 2):
            sets = {n: set_of(cfg, d, seed, sds, discrepancy) for n, d in designs.items()}
            lines.append(f"seed {seed}")
            lines += [f"  {n:12s} {100 * s['acceptance']:6.3f} % of the box; error vs all 40 "
                      f"{error(bounds, s, sets['all 40']):.3f}; "
                      + " ".join(f"{f} [{s['lo'][f]:.3g}, {s['hi'][f]:.3g}]" for f in FACTORS) for n, s in sets.items()]
    everything = designs["all 40"]
    both = everything[np.all([abs(everything[r] - targets[r][0]) <= half[r] for r in targets], axis=0)]
    lines += [f"bands (lab +- 2 combined sd): { {r: f'{targets[r][0]} +- {half[r]:.2f}' for r in targets} }",
              "runs within both bands as measured:", both.round(3).to_string(index=False),
              "hold-out: each design's surrogates (GP seed 20190101) at the other design's runs"]
    for a, b in (("LHS-27", "calibrate-13"), ("calibrate-13", "LHS-27")):
        lines.append(f"  {a} on {b}'s {len(designs[b])} runs: " + holdout(cfg, designs[a], designs[b], sds, half))
    lines.append("the calibration's rounds replayed with the discrepancy (round r: its first 8 + r points, round_seed)")
    history = []
    for r in range(len(designs["calibrate-13"]) - 7):
        s = set_of(cfg, designs["calibrate-13"].iloc[:8 + r], sequential.round_seed(cfg["doe"]["seed"], r), sds, True)
        lines.append(f"  round {r}: {8 + r} points, {100 * s['acceptance']:.2f} % of the box, converged "
                     f"{sequential.converged([*history, s])}")
        history.append(s)
    return "\n".join(lines)


main = main_of("analyses.sets_vs_all", __doc__, OUT, lambda cfg, args: report(cfg))


if __name__ == "__main__":
    main()
