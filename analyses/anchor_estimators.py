"""The anchor angle's estimators on the kept runs with a particle snapshot (issue 36 item 5): today's
(measure.angles.heap_angles, the mean of 4 per-side flank fits, recomputed from particles.npz beside
result.json's aor_deg) against two that fit one shared-apex cone to more of the heap (measure.heap_fit:
"silhouettes", the 4 whole side silhouettes; "surface", the plate's top-surface map). Full size (profile
paper): the Table 2 seeds' mean and sd (1 df) and the other points; quick (reference/default_run_2026-12-21/quick_s2):
each estimator's residual sd about a linear fit in the 4 factors (its df), the mean difference new - current
(its sd and standard error), the slopes d(angle)/d(cc_stat) and d(angle)/d(ca_stat) [deg per unit] with
their standard errors; per estimator the within-run sd of its 4 pieces (sides or quadrants, pooled, 3 df a
run). Verdict (the issue's rule): adopt an estimator only if its seed sd (full size) and residual sd (quick)
are both lower than today's and its mean agrees with today's within noise on both rigs (|mean difference|
< 2 standard errors).

    python3 -m analyses.anchor_estimators [--config PATH] [--out FILE]
"""
import numpy as np
import pandas as pd
from scipy import stats

from analyses.common import factors, main_of, runs
from core import layout, names
from core.jsonio import read_json
from core.names import FACTORS
from geometry import rigs
from measure import angles, heap_fit
from postproc.report_data import particles

OUT = "paper_calibration/anchor_estimators.txt"
NEW = ("silhouettes", "surface")
ESTIMATORS = ("current", *NEW)
DIAGNOSTICS = ("sides", "top_margin")
FULL = ("anchor_table2_s2*", "paper_calibration/s2/anchor_table2_s2*", "paper_calibration/s2/anchor_s2_*")
QUICK = ("default_run_2026-12-21/quick_s2/anchor_s2_*",)


def snapshot_runs(cfg, patterns):
    """The usable run folders (analyses.common.runs) of the glob patterns below the reference folder that hold
    particles.npz, sorted by name, each once."""
    top = layout.reference_dir(cfg)
    found = {d.name: d for p in patterns for d in runs(cfg, top / p) if (d / names.PARTICLES_NPZ).is_file()}
    return [found[k] for k in sorted(found)]


def estimates(folder):
    """(result.json, {estimator: (angle [deg], its 4 pieces [deg])}) of a run folder's snapshot, the rig as the
    run had it (the rim top after the lift: ANCHOR_PLATE_Z + lift time x speed + wall height; inner = the kernel
    diameter); two diagnostics without pieces: "sides" (the mean of silhouettes' 4 per-side fits: more cells,
    no shared apex) and "top_margin" (silhouettes with heap_angles' top margin: a shared apex, today's cells)."""
    doc, res = read_json(folder / names.PARAMS), read_json(folder / names.RESULT)
    p = doc["params"]
    c, r = particles(folder / names.PARTICLES_NPZ)
    rig = dict(floor=rigs.ANCHOR_PLATE_Z + res["lift_sim_time_s"] * p["lift_speed_m_s"] + p["anchor_wall_mm"] * 1e-3,
               tube_radius=p["anchor_tube_diameter_mm"] * 0.5e-3)
    half = p["anchor_side_mm"] * 0.5e-3
    kernel_d = 2e-3 * max(sphere[3] for sphere in doc["setup"]["clumps_mm"][str(p["shape"])])
    now = angles.heap_angles(c, r, (0.0, 0.0), half, kernel_d=kernel_d, fill_height_m=res["available_mm"] * 1e-3,
                             **rig)
    sil, surf = (f(c, r, half, inner=kernel_d, **rig) for f in (heap_fit.cone_silhouettes, heap_fit.cone_surface))
    top = heap_fit.cone_silhouettes(c, r, half, inner=kernel_d, top_margin=None, **rig)
    return res, {"current": (now["mean_deg"], now["angles_deg"]), "silhouettes": (sil["angle_deg"], sil["parts_deg"]),
                 "surface": (surf["angle_deg"], surf["parts_deg"]), "sides": (np.mean(sil["parts_deg"]), []),
                 "top_margin": (top["angle_deg"], [])}


def table(cfg, patterns):
    """DataFrame, one row per run: run, the factors, result_deg (result.json), per estimator its angle and the sd of
    its 4 pieces (<estimator>_sd4), the current estimator's sides (side1-side4) and its deviation from result.json
    (max over the mean and the sides, dev_deg)."""
    rows = []
    for d in snapshot_runs(cfg, patterns):
        res, est = estimates(d)
        row = {"run": d.name, **factors(d), "result_deg": res["aor_deg"]}
        for name, (a, parts) in est.items():
            row[name] = a
            if len(parts):
                row[f"{name}_sd4"] = float(np.std(parts, ddof=1))
        row.update({f"side{k + 1}": a for k, a in enumerate(est["current"][1])})
        row["dev_deg"] = float(np.max(np.abs(np.append(est["current"][1], est["current"][0])
                                             - np.append(res["aor_positions_deg"], res["aor_deg"]))))
        rows.append(row)
    return pd.DataFrame(rows)


def linear_fit(t, column):
    """(residual sd [deg], df, {factor: (slope, standard error)} [deg per unit], residuals) of a least-squares
    fit of t[column] on an intercept and the 4 factors."""
    X = np.column_stack([np.ones(len(t)), t[list(FACTORS)].to_numpy(float)])
    y = t[column].to_numpy(float)
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ coef
    dof = len(y) - X.shape[1]
    sd = float(np.sqrt(resid @ resid / dof)) if dof > 0 else float("nan")
    se = sd * np.sqrt(np.diag(np.linalg.pinv(X.T @ X)))
    return sd, dof, {f: (float(coef[k + 1]), float(se[k + 1])) for k, f in enumerate(FACTORS)}, resid


def pitman_morgan(e1, e2, dof):
    """Two-sided p of equal variances of paired residuals e1, e2 (correlation of e1 + e2 with e1 - e2 on dof - 1
    df; residuals of one design, so approximate)."""
    rho = np.corrcoef(e1 + e2, e1 - e2)[0, 1]
    k = dof - 1
    return float(2 * stats.t.sf(abs(rho) * np.sqrt(k / (1 - rho ** 2)), k)) if k > 0 else float("nan")


def difference(t, name):
    """(mean, sd, standard error, n) of t[name] - t.current [deg]."""
    d = (t[name] - t.current).to_numpy(float)
    sd = float(np.std(d, ddof=1)) if d.size > 1 else float("nan")
    return float(d.mean()), sd, sd / np.sqrt(d.size), d.size


def pooled_sd4(t, name):
    """Within-run sd [deg] of an estimator's 4 pieces, pooled over the runs (3 df each)."""
    return float(np.sqrt(np.mean(t[f"{name}_sd4"] ** 2)))


def run_lines(t):
    """The per-run table's text."""
    cols = ["run", "result_deg", *ESTIMATORS, "side1", "side2", "side3", "side4", *(f"{e}_sd4" for e in ESTIMATORS)]
    return t[cols].rename(columns=lambda c: c.replace("_deg", "")).round(2).to_string(index=False).splitlines()


def report(cfg):
    """The analysis' text (module doc)."""
    full, quick = table(cfg, FULL), table(cfg, QUICK)
    both = pd.concat([full, quick])
    seeds = full[full.run.str.startswith("anchor_table2_s2")]
    lines = [f"runs with a snapshot: full size {len(full)} ({len(seeds)} Table 2 seeds), quick {len(quick)}; "
             f"today's estimator recomputed from them: max |recomputed - result.json| {both.dev_deg.max():.1e} deg "
             "(mean and sides; float32 centres)",
             "angles [deg]: current = heap_angles (mean of 4 flank fits), silhouettes / surface = heap_fit's "
             "shared-apex cones; side1-4: current's +x, +y, -x, -y; *_sd4: sd of each estimator's 4 pieces", "full size:"]
    lines += ["  " + s for s in run_lines(full)] + ["quick:"] + ["  " + s for s in run_lines(quick)]
    lines.append("within-run sd of the 4 pieces, pooled [deg]: "
                 + ", ".join(f"{e} {pooled_sd4(full, e):.2f} (full) / {pooled_sd4(quick, e):.2f} (quick)"
                             for e in ESTIMATORS))
    fits = {e: linear_fit(quick, e) for e in ESTIMATORS}
    seed_sd = {e: float(np.std(seeds[e], ddof=1)) if len(seeds) > 1 else float("nan") for e in ESTIMATORS}
    lines.append(f"full-size Table 2 seeds ({', '.join(seeds.run)}): " + "; ".join(
        f"{e} mean {seeds[e].mean():.2f} sd {seed_sd[e]:.2f} ({len(seeds) - 1} df)" for e in ESTIMATORS))
    points = full.assign(point=np.where(full.run.isin(seeds.run), "Table 2", full.run)).groupby("point", sort=False)
    lines.append("full size, new - current per point [deg]: " + "; ".join(
        f"{pt} ({len(g)} run{'s' * (len(g) > 1)}) " + ", ".join(f"{e} {(g[e] - g.current).mean():+.2f}" for e in NEW)
        for pt, g in points))
    sd_q, dof = fits["current"][0], fits["current"][1]
    lines.append(f"quick, linear fit in {', '.join(FACTORS)} ({len(quick)} runs, {dof} df): " + "; ".join(
        f"{e} residual sd {fits[e][0]:.2f}, d/d(cc_stat) {fits[e][2]['cc_stat'][0]:+.1f} +- {fits[e][2]['cc_stat'][1]:.1f}, "
        f"d/d(ca_stat) {fits[e][2]['ca_stat'][0]:+.1f} +- {fits[e][2]['ca_stat'][1]:.1f}" for e in ESTIMATORS))
    verdicts = []
    for e in NEW:
        agree = []
        for label, t in (("full size", full), ("quick", quick)):
            m, sd, se, n = difference(t, e)
            agree.append(abs(m) < 2 * se)
            p = 2 * stats.t.sf(abs(m) / se, n - 1) if n > 1 else float("nan")
            lines.append(f"{e} - current, {label} ({n} runs): mean {m:+.2f}, sd {sd:.2f}, se {se:.2f} (t-test p {p:.2f})")
        p_var = pitman_morgan(fits[e][3], fits["current"][3], dof)
        lower = seed_sd[e] < seed_sd["current"] and fits[e][0] < sd_q
        lines.append(f"{e}: seed sd {seed_sd[e]:.2f} vs {seed_sd['current']:.2f}, quick residual sd {fits[e][0]:.2f} vs "
                     f"{sd_q:.2f} (equal variances, Pitman-Morgan p {p_var:.2f}): "
                     f"{'lower' if lower else 'not lower'}; mean {'agrees' if all(agree) else 'does not agree'} "
                     f"within 2 se (full size / quick: {'yes' if agree[0] else 'no'} / {'yes' if agree[1] else 'no'})")
        verdicts.append(f"{e}: {'adopt' if lower and all(agree) else 'do not adopt'}")
    for e in DIAGNOSTICS:
        lines.append(f"diagnostic {e}: quick residual sd {linear_fit(quick, e)[0]:.2f}; seed sd "
                     f"{np.std(seeds[e], ddof=1):.2f}; mean - current {difference(full, e)[0]:+.2f} (full size), "
                     f"{difference(quick, e)[0]:+.2f} (quick)")
    lines.append("verdict (adopt only if the sd is lower and the mean agrees within noise): " + "; ".join(verdicts))
    return "\n".join(lines)


main = main_of("analyses.anchor_estimators", __doc__, OUT, lambda cfg, args: report(cfg))


if __name__ == "__main__":
    main()
