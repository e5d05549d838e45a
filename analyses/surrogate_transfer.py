"""Does the GP input warp ([analysis] gp_warp: postproc.surrogates.GPSurrogate) help the sequential calibration? On the committed quick runs
(2-sphere, both rigs at the same points: the default run's, the calibration's and the LHS-27's designs, their set
checks and replicates):

1. transfer: GPs (doe.sequential.fit_models) fitted to one design's points predict every other point's angles;
   RMSE [deg] and z rms (error / sqrt(sd of the mean^2 + seed sd^2); 1 for an honest sd), warped and not;
2. pseudo-truth: the default chain (the quick profile's init, budget and check, batches of Q;
   doe.sequential.run_rounds and doe.calibrate.set_check) run REPS times on a truth fitted to all those runs
   (bucket: quadratic OLS, anchor: stepwise OLS: neither family is warped) plus normal seed noise of the default
   run's seed sd; per variant the
   mean number of check points matching both bands and of check points whose true mean lies in the band; and
   the ideal check: 8 points drawn uniformly from the truth's own set.

    python3 -m analyses.surrogate_transfer [--config PATH] [--out FILE]
"""
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from analyses.common import comparison, main_of, pairs, problem
from core import config
from core import layout
from core.names import FACTORS
from doe import calibrate, sequential
from postproc import surrogates

OUT = Path("default_run_2026-12-21") / "surrogate_transfer.txt"
REPS = 32              # pseudo-truth replications per variant
Q = 2                  # the default run's batch: ./run_all.sh on 2 cores
RESPONSES = ("bucket_aor_deg", "anchor_aor_deg")


def pool(cfg):
    """DataFrame of every committed paired quick run: factors, both angles, `design` (its folder) and `key`."""
    top = comparison(cfg)
    folders = {"default run": layout.reference_dir(cfg) / "default_run_2026-12-21" / "quick_s2",
               **{name: top / name / "runs" for name in ("calibrate", "lhs27", "set_check", "replicates")}}
    out = pd.concat([pairs(cfg, folder).assign(design=design) for design, folder in folders.items()], ignore_index=True)
    out["key"] = out[list(FACTORS)].round(5).astype(str).agg("_".join, axis=1)
    return out


def variants(cfg):
    """{name: GP input warp} compared: the config's analysis.gp_warp and none."""
    return {f"warp {cfg['analysis']['gp_warp']:g}": cfg["analysis"]["gp_warp"], "no warp": 1.0}


TRAIN = {"default run rounds (16)": lambda d: (d.design == "default run") & ~d.run.str.startswith("check"),
         "calibration (13)": lambda d: d.design == "calibrate",
         "LHS-27": lambda d: (d.design == "lhs27") & d.run.str.startswith("p")}


def transfer(data, prob, warps):
    """Rows: train design, variant (warps {name: warp}), response, n train / test, RMSE, z rms."""
    rows = []
    for train, pick in TRAIN.items():
        tr = data[pick(data)]
        te = data[~data.key.isin(tr.key)]
        for name, warp in warps.items():
            models = sequential.fit_models(tr[list(FACTORS)], {r: tr[r].to_numpy() for r in RESPONSES}, replace(prob, warp=warp))
            for r, m in models.items():
                mu, sd = m.predict(te[list(FACTORS)], return_std=True)
                err = te[r].to_numpy() - mu
                rows.append({"train": train, "variant": name, "angle": r.split("_")[0], "n_train": len(tr), "n_test": len(te),
                             "rmse": np.sqrt(np.mean(err ** 2)),
                             "z_rms": np.sqrt(np.mean(err ** 2 / (sd ** 2 + prob.seed_sd[r] ** 2)))})
    return pd.DataFrame(rows)


def chain(truth, prob, rep, seq):
    """(matched, true means in the band, checked) of one default chain (seq: the quick profile's sequential table:
    init, budget, check) on the pseudo-truth, replication `rep`."""
    rng = np.random.default_rng(1000 + rep)

    def evaluate(X):
        return {r: m.predict(X[list(FACTORS)]) + rng.normal(0.0, prob.seed_sd[r], len(X)) for r, m in truth.items()}
    p = prob.reseeded(prob.seed + rep)
    records = sequential.run_rounds(evaluate, p, seq["init"], Q, seq["budget"])
    check = calibrate.set_check(records, p, seq["check"], evaluate)
    pts = pd.DataFrame(check["points"])
    inside = int(p.matches({r: m.predict(pts[list(FACTORS)]) for r, m in truth.items()}).sum()) if len(pts) else 0
    return check["matched"], inside, check["checked"]


def ideal(truth, prob, n=200000, draws=4000):
    """(share of the box in the truth's set, mean matched of 8 points drawn from it at fresh seeds, P(>= 6 of 8))."""
    rng = np.random.default_rng(5)
    lo, hi = np.array(list(prob.bounds.values())).T
    X = pd.DataFrame(rng.uniform(lo, hi, (n, len(lo))), columns=list(prob.bounds))
    inside = X[prob.matches({r: m.predict(X) for r, m in truth.items()})]
    matched = []
    for _ in range(draws):
        pts = inside.iloc[rng.choice(len(inside), 8, replace=False)]
        matched.append(prob.matches({r: m.predict(pts) + rng.normal(0.0, prob.seed_sd[r], 8) for r, m in truth.items()}).sum())
    return len(inside) / n, float(np.mean(matched)), float(np.mean(np.array(matched) >= 6))


def report(cfg):
    """The analysis' text (module doc)."""
    warnings.simplefilter("ignore")
    seq = config.sequential(cfg, "quick")
    sds = seq["seed_sd_deg"]
    prob, data, warps = problem(cfg, sds), pool(cfg), variants(cfg)
    lines = [f"{len(data)} paired runs at {data.key.nunique()} points; seed sd {sds}",
             "1. transfer (fit on one design, predict the others' points):",
             transfer(data, prob, warps).round(2).to_string(index=False)]
    truth = {"bucket_aor_deg": surrogates.fit("quadratic", data[list(FACTORS)], data.bucket_aor_deg.to_numpy(), prob.bounds),
             "anchor_aor_deg": surrogates.fit("stepwise", data[list(FACTORS)], data.anchor_aor_deg.to_numpy(), prob.bounds)}
    lines.append(f"2. pseudo-truth, {REPS} default chains per variant (init {seq['init']}, batches of {Q}, "
                 f"budget {seq['budget']}, check {seq['check']}):")
    for name, warp in warps.items():
        out = np.array([chain(truth, replace(prob, warp=warp), rep, seq) for rep in range(REPS)])
        lines.append(f"  {name}: matched {out[:, 0].mean():.2f} of {out[:, 2].mean():.2f} checked "
                     f"(sd {out[:, 0].std(ddof=1):.2f}; >= 6 in {np.mean(out[:, 0] >= 6):.0%} of chains); "
                     f"true mean in the band {out[:, 1].mean():.2f}")
    share, mean, p6 = ideal(truth, prob)
    lines.append(f"  ideal (8 points uniform over the truth's set, {share:.1%} of the box): matched {mean:.2f} of 8, "
                 f">= 6 in {p6:.0%}")
    return "\n".join(lines)


main = main_of("analyses.surrogate_transfer", __doc__, OUT, lambda cfg, args: report(cfg))


if __name__ == "__main__":
    main()
