"""What a calibration needs beside the paper's method (postproc.analysis): the noise floor from
the replicates at the design centre, surrogates of each response compared by k-fold
cross-validation, the calibrated set, Sobol indices and the Pareto front of the two MSEs.

Responses (on the best shape's runs, design points and replicates together):
  bucket_aor_deg, anchor_aor_deg: the angles;  bucket_mse_mm2, anchor_mse_deg2: eq. 1 / eq. 2.
The family with the lowest CV RMSE (within 5 %, the simplest first: postproc.surrogates.compare)
is used for everything that follows, with the model discrepancy its out-of-fold errors show
added to its sd (surrogates.discrepancy_sd). Files in results/<profile>/analysis/: noise.csv,
surrogates.csv, calibrated_set.csv (a sample of the set), calibrated_factors.csv, sobol.csv,
pareto.csv and calibration.json (all of it, for the report and summary.json). Replicates that agree
exactly (sd 0) add no seed noise anywhere, and cv_rmse_over_noise_sd is then null.
"""
import numpy as np
import pandas as pd

from core import problem
from core.names import FACTORS
from postproc import calibrated_set, noise, pareto, sensitivity, surrogates

RESPONSES = {"bucket_aor_deg": ("bucket", "aor_deg"), "anchor_aor_deg": ("anchor", "aor_deg"),
             "bucket_mse_mm2": ("bucket", "mse"), "anchor_mse_deg2": ("anchor", "mse")}
SAMPLE_ROWS = 2000            # rows of the calibrated set written to calibrated_set.csv
SOBOL_N = 1024                # base sample of the Sobol indices (n (d + 2) surrogate calls)


def is_replicate(points):
    """Rows of the replicates at the design centre (points c1, c2, ...; design points are p01, ...,
    ./study calibrate's r01_00, ..., check_r03_00, ...)."""
    return pd.Series(points).astype(str).str.fullmatch(r"c\d+").to_numpy()


def response_data(errors, shape):
    """{response: (X DataFrame, y array, replicate mask)} of one shape (errors: analysis mse.csv rows)."""
    out = {}
    for name, (test, column) in RESPONSES.items():
        g = errors[(errors["shape"] == shape) & (errors["test"] == test)]
        out[name] = (g[list(FACTORS)].reset_index(drop=True), g[column].to_numpy(float), is_replicate(g["point"]))
    return out


def noise_table(errors):
    """noise.csv: per shape and response the replicate mean, sd and n."""
    rows = []
    for shape in sorted(errors["shape"].unique()):
        for name, (_, y, rep) in response_data(errors, shape).items():
            rows.append({"shape": int(shape), "response": name, **noise.noise_floor(y[rep])})
    return pd.DataFrame(rows)


def lack_of_fit(model, X, y):
    """Pure-error lack-of-fit test of a stepwise surrogate, or None without replicates or df."""
    try:
        return noise.lack_of_fit(X.to_numpy(), y, model.predict(X), len(model.terms) + 1)
    except ValueError:
        return None


def predicted_bridge(models, seed_sd, references):
    """Scale bridge from the design: the paper-size reference runs (postproc.rig_check.reference_runs)
    of each rig and point beside this profile's surrogate prediction at their parameters. models:
    {response: Surrogate} of the angles; seed_sd: {response: replicate sd}. Per rig and point: rig,
    point, predicted_deg, paper_deg (mean of its m seeds), paper_n = m, diff_deg and diff_sd_deg =
    sqrt(surrogate sd^2 + seed sd^2 / m) (the surrogate's sd with its discrepancy_sd; the paper runs'
    scatter taken equal to this profile's seed sd: one or two runs cannot measure it), within =
    |diff| <= 2 diff_sd [deg]."""
    groups = {}
    for ref in references:
        groups.setdefault((ref["rig"], ref["point"]), []).append(ref)
    rows = []
    for (rig, point), refs in groups.items():
        r, paper, m = f"{rig}_aor_deg", float(np.mean([ref["aor_deg"] for ref in refs])), len(refs)
        mean, sd = models[r].predict(pd.DataFrame([refs[0]["factors"]]), return_std=True)
        diff, diff_sd = float(mean[0] - paper), float(np.hypot(sd[0], seed_sd[r] / np.sqrt(m)))
        rows.append({"rig": rig, "point": point, "predicted_deg": float(mean[0]), "paper_deg": paper,
                     "paper_n": m, "diff_deg": diff, "diff_sd_deg": diff_sd, "within": bool(abs(diff) <= 2 * diff_sd)})
    return rows


def replicate_sd(errors, shape):
    """{response: replicate sd} of one shape (noise_table; nan without replicates)."""
    rows = noise_table(errors)
    return {r: float(rows[(rows["shape"] == shape) & (rows.response == r)]["sd"].iloc[0]) for r in RESPONSES}


def surrogate_choice(cfg, data, sd, bounds, responses=tuple(RESPONSES)):
    """({response: the family best by k-fold CV, fitted, with the CV's discrepancy_sd}, CV table
    rows) of `responses` of response_data."""
    an, chosen, comparison = cfg["analysis"], {}, []
    for r in responses:
        X, y, _ = data[r]
        cmp = surrogates.compare(X, y, k=min(an["cv_folds"], len(y)), seed=an["seed"], bounds=bounds, noise_sd=sd[r])
        best = cmp[cmp.best].iloc[0]
        delta = best.discrepancy_sd if np.isfinite(best.discrepancy_sd) else 0.0
        chosen[r] = surrogates.fit(best.family, X, y, bounds=bounds, seed=an["seed"], noise_sd=sd[r],
                                   discrepancy_sd=delta)
        lof = lack_of_fit(surrogates.fit("stepwise", X, y, bounds=bounds, seed=an["seed"]), X, y)
        comparison += [{"response": r, **row, "noise_sd": sd[r], "lack_of_fit_p_stepwise": lof and lof["p"]}
                       for row in cmp.to_dict("records")]
    return chosen, comparison


def over_noise(value, sd):
    """value / sd, None when the replicate sd is 0 (replicates that agree exactly: no seed noise to
    measure against) or nan (no replicates)."""
    return float(value / sd) if np.isfinite(sd) and sd > 0 else None


def finite_sd(sd):
    """{response: sd, 0 where nan} (no replicates: no seed noise to add)."""
    return {r: (v if np.isfinite(v) else 0.0) for r, v in sd.items()}


def shape_bridge(cfg, errors, shape, bounds, references):
    """predicted_bridge of `shape` from its own angle surrogates (for a shape that is not the best one)."""
    sd = replicate_sd(errors, shape)
    angles = ("bucket_aor_deg", "anchor_aor_deg")
    models, _ = surrogate_choice(cfg, response_data(errors, shape), sd, bounds, angles)
    return predicted_bridge(models, finite_sd(sd), references)


def calibrate(cfg, errors, shape, bounds, references=()):
    """Everything of the module docstring for `shape`, and the predicted scale bridge to the
    paper-size `references` of `shape` (predicted_bridge); returns (calibration dict, {file: DataFrame})."""
    an = cfg["analysis"]
    data = response_data(errors, shape)
    sd = replicate_sd(errors, shape)
    chosen, comparison = surrogate_choice(cfg, data, sd, bounds)
    tables = {"surrogates": pd.DataFrame(comparison)}
    targets = problem.targets(cfg)
    seed_sd = {r: v for r, v in finite_sd(sd).items() if r in targets}
    cs = calibrated_set.calibrated_set({r: chosen[r] for r in targets},
                                       problem.CalibrationProblem(bounds, targets, seed_sd, an["seed"]),
                                       n=an["n_random"] * 4)
    tables["calibrated_set"] = cs["accepted"].head(SAMPLE_ROWS)
    tables["calibrated_factors"] = cs["factors"]
    sobol = pd.concat([sensitivity.sobol_indices(chosen[r].predict, bounds, n=SOBOL_N, seed=an["seed"])
                       .assign(response=r) for r in RESPONSES])
    tables["sobol"] = sobol
    grid = pd.DataFrame(np.random.default_rng(an["seed"]).uniform(*np.array(list(bounds.values())).T,
                                                                  size=(an["n_random"], len(bounds))),
                        columns=list(bounds))
    for r in ("bucket_mse_mm2", "anchor_mse_deg2"):
        grid[r] = chosen[r].predict(grid)
    tables["pareto"] = pareto.front(grid, "bucket_mse_mm2", "anchor_mse_deg2")
    best = tables["surrogates"][tables["surrogates"].best]
    calibration = {
        "shape": int(shape),
        "noise": {r: {"sd": sd[r], "n": int(data[r][2].sum())} for r in RESPONSES},
        "surrogates": {row.response: {"family": row.family, "cv_rmse": row.cv_rmse,
                                      "cv_rmse_over_noise_sd": over_noise(row.cv_rmse, sd[row.response]),
                                      "cv_z_rms": row.cv_z_rms, "cv_within_2sd": row.cv_within_2sd,
                                      "discrepancy_sd": chosen[row.response].discrepancy_sd}
                       for row in best.itertuples()},
        "calibrated_set": {row.factor: {"lo": row.lo, "hi": row.hi, "verdict": row.verdict, "text": row.text}
                           for row in cs["factors"].itertuples()},
        "calibrated_set_size": len(cs["accepted"]), "calibrated_set_acceptance": cs["acceptance"],
        "calibrated_set_nearest": cs["nearest"],
        "sobol": {r: {row.factor: {"S1": row.S1, "S1_conf": row.S1_conf, "ST": row.ST, "ST_conf": row.ST_conf}
                      for row in g.itertuples()} for r, g in sobol.groupby("response")},
        "pareto_points": len(tables["pareto"]),
        "bridge": predicted_bridge({r: chosen[r] for r in targets}, seed_sd, references), "bridge_shape": int(shape)}
    return calibration, tables


def free_factor_reasons(calibration, free, design_points):
    """{factor: why} for each factor the desirability optimum leaves free: its largest total Sobol
    index over the two MSE responses (small: no effect in these tests), or the design size."""
    out = {}
    for f in free:
        st = max(calibration["sobol"][r][f]["ST"] for r in ("bucket_mse_mm2", "anchor_mse_deg2"))
        out[f] = (f"total Sobol index at most {st:.2f} on the two MSEs: little effect in these tests" if st < 0.1
                  else f"total Sobol index {st:.2f} on an MSE surrogate, yet no stepwise term entered with "
                       f"{design_points} design points: the design is too small to resolve it")
    return out


def in_set(calibration, point):
    """Whether `point` {factor: value} lies inside every factor interval of the calibrated set."""
    cs = calibration["calibrated_set"]
    return all(np.isfinite(cs[f]["lo"]) and cs[f]["lo"] <= point[f] <= cs[f]["hi"] for f in FACTORS)


