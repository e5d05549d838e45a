"""`./study analyze`: MSE per run (eq. 1, eq. 2), shape comparison, stepwise
meta-models per shape and test, desirability optimum (§DEM sensitivity and
optimization criteria, §Data analysis).

Files written to results/<profile>/analysis/:
  mse.csv          one row per run: factors, mse (recomputed from the run's saved
                   profile or angles against the current lab data), mean_abs_error
                   (bucket: mm over the cells; anchor: deg over the measured sides, `sides`
                   of 4: a side that fell back to the default angle is not counted)
  shapes.csv       per shape: percentiles of mean_abs_error per test, CPU h per
                   simulation per test, score, best
  metamodels.json  {shape: {test: MetaModel.to_dict()}}
  optimum.json     best shape's desirability optimum (and its inputs)
  desirability_samples.csv, profiles.csv   for Fig. 9
  made_from.json   {"runs.csv": sha256} of the runs.csv analysed (core.provenance)
Optimum: Derringer-Suich desirability (minimise both MSEs, geometric mean)
over n_random seeded points through the best shape's two meta-models. If
neither meta-model selected a term (too few or too noisy runs), the data do
not identify an optimum: the design point with the best desirability of the
observed MSEs is reported instead, and optimum.json says so ('method').
Shape rule: see `shape_rule` (scales and tie from config [analysis]).
"""
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from core import atomic, jsonio, lab, layout, names, problem, provenance, result_schema
from core.config import data_path
from core.names import FACTORS, TESTS
from measure import mse
from postproc import calibration, desirability, stepwise
from postproc.rig_check import reference_runs

RESPONSE = {"bucket": "mse_mm2", "anchor": "mse_deg2"}
PERCENTILES = (10, 20, 50, 80, 90)


def shape_rule(cfg):
    """(rule as text, {test: error scale}) used to choose the best shape."""
    an = cfg["analysis"]
    h, a, tie = an["shape_height_scale_mm"], an["shape_angle_scale_deg"], an["shape_cost_tie"]
    text = (f"score = P20(bucket mean height error) / {h:g} mm + P20(anchor mean angle error) / {a:g} deg "
            f"(the lab's mean height band and AOR sd, §DEM sensitivity and calibration); the lowest score "
            f"wins, unless a shape within {tie:.0%} of it costs less CPU time per simulation.")
    return text, {"bucket": h, "anchor": a}


def run_errors(cfg, root, runs):
    """mse.csv rows: eq. 1 / eq. 2 recomputed from each run's saved data."""
    x_lab, h_lab = lab.lab_profile(data_path(cfg, cfg["lab"]["bucket_profile_csv"]))
    lab_len = cfg["rigs"]["bucket"]["length_mm"]
    rows = []
    for r in runs.to_dict("records"):
        out = {k: r[k] for k in ("run_id", "test", "shape", "point", *FACTORS)}
        if r["test"] == "bucket":
            prof = pd.read_csv(layout.run_dir(root, r) / names.PROFILE_CSV)
            cell = float(prof.x_mm.iloc[1] - prof.x_mm.iloc[0])
            length = float(prof.x_mm.iloc[-1] + cell / 2)
            _, h_ref = lab.profile_for_rig(x_lab, h_lab, lab_len, length, cell)
            out["mse"] = mse.bucket_mse(prof.h_sim_mm.to_numpy(), h_ref)
            out["mean_abs_error"] = float(np.mean(np.abs(prof.h_sim_mm.to_numpy() - h_ref)))
        else:
            res = result_schema.load("anchor", layout.run_dir(root, r) / names.RESULT)
            angles = np.asarray([a for _, a in result_schema.measured_sides(res)])
            out["sides"] = len(angles)
            out["mse"] = mse.anchor_mse(angles, cfg["lab"]["anchor_aor_deg"])
            out["mean_abs_error"] = float(np.mean(np.abs(angles - cfg["lab"]["anchor_aor_deg"])))
        out["aor_deg"] = r["aor_deg"]
        out["cpu_h"] = r["cpu_h"]
        rows.append(out)
    return pd.DataFrame(rows)


def compare_shapes(cfg, errors):
    """shapes.csv: error percentiles and cost per shape, and the best shape by `shape_rule`."""
    _, scale = shape_rule(cfg)
    rows = []
    for shape, g in errors.groupby("shape"):
        row = {"shape": int(shape)}
        for test in TESTS:
            e = g.loc[g.test == test, "mean_abs_error"]
            for p in PERCENTILES:
                row[f"{test}_p{p}"] = float(np.percentile(e, p)) if len(e) else np.nan
            row[f"{test}_cpu_h_per_sim"] = float(g.loc[g.test == test, "cpu_h"].mean())
        row["score"] = row["bucket_p20"] / scale["bucket"] + row["anchor_p20"] / scale["anchor"]
        row["cpu_h_per_sim"] = row["bucket_cpu_h_per_sim"] + row["anchor_cpu_h_per_sim"]
        rows.append(row)
    table = pd.DataFrame(rows)
    best_score = table.score.min()
    near = table[table.score <= best_score * (1 + cfg["analysis"]["shape_cost_tie"])]
    best = int(near.sort_values("cpu_h_per_sim").iloc[0]["shape"])
    table["best"] = table["shape"] == best
    return table, best


def fit_metamodels(cfg, errors):
    """{shape: {test: MetaModel}} by stepwise OLS on the four factors and their two-way interactions."""
    an, bounds = cfg["analysis"], problem.bounds(cfg)
    models = {}
    for (shape, test), g in errors.groupby(["shape", "test"]):
        df = g[list(FACTORS)].assign(**{RESPONSE[test]: g["mse"].to_numpy()})
        models.setdefault(int(shape), {})[test] = stepwise.fit_stepwise(
            df, RESPONSE[test], FACTORS, bounds=bounds, p_enter=an["p_enter"], p_leave=an["p_leave"],
            cv_folds=an["cv_folds"], seed=an["seed"])
    return models


def best_observed(errors):
    """Factors of the design point with the highest desirability of its observed MSEs."""
    wide = errors.pivot_table(index="point", columns="test", values="mse")
    d = desirability.overall([desirability.d_minimize(wide[t].to_numpy(), wide[t].min(), wide[t].max())
                              for t in TESTS])
    point = wide.index[int(np.argmax(d))]
    row = errors[errors.point == point].iloc[0]
    return {f: float(row[f]) for f in FACTORS}


def analyze(cfg, root):
    """Run the whole analysis for a results folder; returns the summary dict written to optimum.json.
    The files are written into a folder aside, with made_from.json (the sha256 of the runs.csv they
    come from), and swapped in whole: a crash leaves the previous analysis/ as it was."""
    root = Path(root)
    made_from = provenance.record(root, [layout.RUNS_CSV])
    runs = pd.read_csv(root / layout.RUNS_CSV)
    out = atomic.aside(root / layout.ANALYSIS)
    try:
        summary, shapes, models = _analyze(cfg, root, runs, out)
        jsonio.write_json(out / provenance.RECORD, made_from)
        atomic.swap_dir(out, root / layout.ANALYSIS)
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return summary, shapes, models


def _analyze(cfg, root, runs, out):
    """analyze() writing into the folder `out`."""
    errors = run_errors(cfg, root, runs)
    errors.to_csv(out / layout.MSE_CSV, index=False)
    design = errors[~calibration.is_replicate(errors["point"])]   # the paper's method: the design points only
    shapes, best = compare_shapes(cfg, design)
    shapes.to_csv(out / layout.SHAPES_CSV, index=False)
    models = fit_metamodels(cfg, design)
    jsonio.write_json(out / layout.METAMODELS_JSON, {str(s): {t: m.to_dict() for t, m in tm.items()}
                                               for s, tm in models.items()})
    an, bounds = cfg["analysis"], problem.bounds(cfg)
    chosen = [models[best]["bucket"], models[best]["anchor"]]
    opt = desirability.optimize(chosen, bounds, n=an["n_random"], seed=an["seed"])
    opt["samples"].to_csv(out / layout.SAMPLES_CSV, index=False)
    prof = desirability.profiles(chosen, opt["best"], bounds, targets=opt["targets"])
    pd.concat([df.assign(factor=f) for f, df in prof.items()]).to_csv(out / layout.PROFILES_CSV, index=False)
    identified = any(m.terms for m in chosen)
    best_point = opt["best"] if identified else best_observed(design[design["shape"] == best])
    calib, tables = calibration.calibrate(cfg, errors, best, bounds, reference_runs(cfg, best))
    if not calib["bridge"]:          # no reference runs of the best shape: bridge a shape that has them
        refs = {int(s): reference_runs(cfg, s) for s in sorted(set(errors["shape"]) - {best})}
        shape = next((s for s, runs in refs.items() if runs), None)
        if shape is not None:
            calib["bridge"] = calibration.shape_bridge(cfg, errors, shape, bounds, refs[shape])
            calib["bridge_shape"] = shape
    for name, table in tables.items():
        table.to_csv(out / f"{name}.csv", index=False)
    calibration.noise_table(errors).to_csv(out / layout.NOISE_CSV, index=False)
    free = opt["free_factors"] if identified else list(FACTORS)
    summary = {"best_shape": best, "optimum": {k: float(v) for k, v in best_point.items()},
               "method": "desirability on the meta-models" if identified
               else "best design point (the meta-models selected no term)",
               "predicted_mse": ({k: float(v) for k, v in opt["best_predictions"].items()} if identified
                                 else {m.response: None for m in chosen}),
               "desirability": float(opt["best_desirability"]) if identified else None,
               # a model with no term predicts a constant: its desirability is 1 everywhere and does not steer
               "responses_without_terms": [m.response for m in chosen if not m.terms],
               "free_factors": opt["free_factors"] if identified else [],
               "free_factor_reasons": calibration.free_factor_reasons(calib, free, len(design.point.unique())),
               "optimum_in_calibrated_set": calibration.in_set(calib, best_point),
               "targets": {k: [float(a), float(b)] for k, (a, b) in opt["targets"].items()},
               "n_random": an["n_random"], "seed": an["seed"]}
    jsonio.write_json(out / layout.CALIBRATION_JSON, jsonio.nan_to_null(calib))
    jsonio.write_json(out / layout.OPTIMUM_JSON, summary)
    return summary, shapes, models
