"""Rig check: does a rig's angle of repose respond to friction as it should? (numpy/pandas only)

Input, one row per run: rig (e.g. 'bucket', 'anchor'), point ('low', 'table2', 'high': the friction
level), seed, aor_deg [deg]; optional diagnostics: plateau_cells (bucket), apex_height_mm and
available_mm (anchor), flank_len_kernels, saturated, flank_too_short (bool; missing = not flagged).
Runs without an angle (aor_deg NaN) are left out. references: optional {rig: {point: aor_deg, or
a list of them, one per paper-size seed}} of the paper-scale rig [deg].

Per rig and point: n (runs), mean_deg, sd_deg (seed sd, ddof 1; None for one run),
the mean of each diagnostic given (of a flag: the fraction of runs flagged), paper_deg (the mean
of the paper-size seeds) and paper_n (their number).
Per rig, with sd = the pooled seed sd of its points, sqrt(sum (n_i - 1) sd_i^2 / sum (n_i - 1)) [deg]:
- monotone: mean(high) - mean(low) > 2 sd, and no step between consecutive points present in the
  order low -> table2 -> high falls by more than 2 sd. None if low or high has no runs or no point
  has 2 runs (sd undefined).
- not_saturated: no run has saturated or flank_too_short True. None if the rig has neither column.
- tracks_paper: rise_ratio = (mean(high) - mean(table2)) / (paper high - paper table2); True if
  0.5 <= rise_ratio <= 2. None without references and runs for both table2 and high, or if the
  paper rise is not resolved: |paper rise| <= 2 paper_rise_sd, paper_rise_sd = sd sqrt(1/m_table2
  + 1/m_high) (m: paper-size seeds per point, their seed scatter taken equal to the reduced rig's),
  since a ratio to a rise within its own noise says nothing; tracks_paper_reason says which.
- pass: False if any verdict is False; else None if monotone is None; else True (a verdict that
  is None does not apply).
Scale bridge, per point with a reference: diff_deg = mean - paper_deg, and its sd
diff_sd_deg = sd sqrt(1/n + 1/m): a mean of n seeds beside a mean of m paper-size seeds whose
scatter is taken equal to the reduced rig's (one or two paper-size runs cannot measure it);
within = |diff| <= 2 diff_sd (None without sd).
"""
import numpy as np
import pandas as pd

from core import names, reference
from core.jsonio import read_json
from core.layout import reference_dir
from core.names import FACTORS, TESTS

POINTS = ("low", "table2", "high")
FLAGS = ("saturated", "flank_too_short")
DIAGNOSTICS = ("plateau_cells", "apex_height_mm", "available_mm", "flank_len_kernels") + FLAGS
REQUIRED = ("rig", "point", "seed", "aor_deg")
RATIO_BAND = (0.5, 2.0)


def _validate(runs):
    """ValueError for missing columns, unknown points or a (rig, point, seed) given twice."""
    missing = [c for c in REQUIRED if c not in runs]
    if missing:
        raise ValueError(f"rig check: missing columns {missing}")
    unknown = sorted(set(runs["point"]) - set(POINTS))
    if unknown:
        raise ValueError(f"rig check: unknown points {unknown}; expected {list(POINTS)}")
    if runs.duplicated(["rig", "point", "seed"]).any():
        raise ValueError("rig check: a (rig, point, seed) appears twice")


def _point_table(runs, refs):
    """One row per rig and point with runs (POINTS order): n, mean_deg, sd_deg, diagnostics, paper_deg."""
    diags = [c for c in DIAGNOSTICS if c in runs]
    runs = runs.assign(point=pd.Categorical(runs["point"], POINTS, ordered=True),
                       **{c: runs[c].astype(float) for c in diags})
    groups = runs.groupby(["rig", "point"], sort=True, observed=True)
    table = groups["aor_deg"].agg(n="size", mean_deg="mean", sd_deg="std").join(groups[diags].mean())
    table = table.reset_index()
    table["point"] = table["point"].astype(str)
    paper = [np.atleast_1d(refs.get(rig, {}).get(pt, [])).astype(float) for rig, pt in zip(table["rig"], table["point"])]
    table["paper_deg"] = [a.mean() if a.size else np.nan for a in paper]
    table["paper_n"] = [a.size for a in paper]
    return table


def _pooled_sd(points):
    """Pooled seed sd [deg] of the points (module doc); None without a point of 2 runs."""
    dof = points["n"] - 1
    ok = dof > 0
    return float(np.sqrt((dof[ok] * points["sd_deg"][ok] ** 2).sum() / dof[ok].sum())) if ok.any() else None


def _monotone(means, sd):
    """Monotone verdict (module doc) from the point means [deg] in POINTS order and the pooled sd [deg]."""
    if sd is None or not {"low", "high"} <= set(means.index):
        return None
    no_fall = bool((np.diff(means.to_numpy()) >= -2 * sd).all())
    return bool(means["high"] - means["low"] > 2 * sd) and no_fall


def _not_saturated(runs):
    """not_saturated verdict (module doc) over one rig's runs."""
    flags = [c for c in FLAGS if c in runs and runs[c].notna().any()]
    if not flags:
        return None
    return not bool((runs[flags].astype(float) > 0).to_numpy().any())


def _tracks_paper(rows, sd):
    """(rise_ratio, paper rise, its sd, tracks_paper, reason) of one rig (module doc) [deg];
    rows: {point: stats with mean_deg, paper_deg, paper_n}."""
    need = ("table2", "high")
    if not all(p in rows and rows[p]["paper_n"] > 0 for p in need):
        return None, None, None, None, "no paper-size runs at table2 and high"
    t2, hi = rows["table2"], rows["high"]
    rise = float(hi["paper_deg"] - t2["paper_deg"])
    rise_sd = None if sd is None else sd * float(np.sqrt(1.0 / t2["paper_n"] + 1.0 / hi["paper_n"]))
    ratio = float((hi["mean_deg"] - t2["mean_deg"]) / rise) if rise != 0 else None
    if rise_sd is None or ratio is None or abs(rise) <= 2 * rise_sd:
        return ratio, rise, rise_sd, None, (f"paper rise {rise:+.1f} deg not resolved (2 sd = "
                                            f"{'?' if rise_sd is None else f'{2 * rise_sd:.1f}'} deg): more paper-size seeds needed")
    return ratio, rise, rise_sd, RATIO_BAND[0] <= ratio <= RATIO_BAND[1], f"rise ratio {ratio:.2f}"


def _rig_result(runs, points):
    """{"points", "pooled_sd_deg", "rise_deg", "rise_ratio", "paper_rise_deg", "paper_rise_sd_deg",
    "tracks_paper_reason", "verdicts", "bridge"} of one rig (module doc)."""
    means = points.set_index("point")["mean_deg"]
    sd = _pooled_sd(points)
    rows = points.drop(columns="rig").set_index("point").to_dict("index")
    ratio, paper_rise, paper_rise_sd, tracks, reason = _tracks_paper(rows, sd)
    verdicts = {"monotone": _monotone(means, sd), "not_saturated": _not_saturated(runs), "tracks_paper": tracks}
    failed = any(v is False for v in verdicts.values())
    verdicts["pass"] = False if failed else None if verdicts["monotone"] is None else True
    rise = means["high"] - means["low"] if {"low", "high"} <= set(means.index) else None
    return {"points": {p: {k: _plain(v) for k, v in row.items()} for p, row in rows.items()},
            "pooled_sd_deg": sd, "rise_deg": _plain(rise), "rise_ratio": ratio, "paper_rise_deg": paper_rise,
            "paper_rise_sd_deg": paper_rise_sd, "tracks_paper_reason": reason, "verdicts": verdicts,
            "bridge": _bridge(rows, sd)}


def _bridge(rows, sd):
    """{point: reduced_deg, paper_deg, diff_deg, diff_sd_deg, within} of the points with a paper
    reference (module doc); rows: {point: stats}, sd: the rig's pooled seed sd [deg] or None."""
    out = {}
    for point, row in rows.items():
        paper = _plain(row["paper_deg"])
        if paper is None:
            continue
        diff = float(row["mean_deg"] - paper)
        diff_sd = None if sd is None else sd * float(np.sqrt(1.0 / row["n"] + 1.0 / row["paper_n"]))
        out[point] = {"reduced_deg": float(row["mean_deg"]), "paper_deg": paper, "diff_deg": diff,
                      "diff_sd_deg": diff_sd, "within": None if diff_sd is None else abs(diff) <= 2 * diff_sd}
    return out


def _plain(value):
    """A JSON value: numpy scalars as Python ones, NaN as None."""
    value = value.item() if isinstance(value, np.generic) else value
    return None if isinstance(value, float) and np.isnan(value) else value


def rig_check(runs, references=None):
    """Rig check of a runs DataFrame against optional paper references (module doc).

    Returns ({"rigs": {rig: {"points": {point: stats}, "pooled_sd_deg", "rise_deg", "rise_ratio",
    "paper_rise_deg", "paper_rise_sd_deg", "tracks_paper_reason", "bridge": {point: ...},
    "verdicts": {monotone, not_saturated, tracks_paper, pass}}}} (JSON-able), table): table has one
    row per rig and point, the point stats followed by its rig's sd, ratio and verdicts.
    """
    _validate(runs)
    runs, refs = runs.dropna(subset=["aor_deg"]), references or {}
    points = _point_table(runs, refs)
    rigs = {rig: _rig_result(runs[runs["rig"] == rig], pts)
            for rig, pts in points.groupby("rig", sort=False)}
    per_rig = pd.DataFrame([{"rig": rig, "pooled_sd_deg": r["pooled_sd_deg"], "rise_ratio": r["rise_ratio"],
                             **r["verdicts"]} for rig, r in rigs.items()])
    return {"rigs": rigs}, points.merge(per_rig, on="rig")


def reference_runs(cfg, shape):
    """The paper-size reference runs of `shape` kept in the study's reference folder (<rig>_<point>_s<shape>/,
    more seeds as <rig>_<point>_s<shape>_seed<k>/) of the study's material (core.reference.usable): one dict
    each, {"rig", "point", "seed", "aor_deg", "factors": {factor: value}} (from params.json and result.json)."""
    top, out = reference_dir(cfg), []
    for rig in TESTS:
        for point in POINTS:
            stem = f"{rig}_{point}_s{shape}"
            found = [d for d in [top / stem, *sorted(top.glob(stem + "_seed*"))] if (d / names.RESULT).is_file()]
            for folder in reference.usable(cfg, found):
                params = read_json(folder / names.PARAMS)["params"]
                out.append({"rig": rig, "point": point, "seed": int(params["seed"]),
                            "aor_deg": read_json(folder / names.RESULT)["aor_deg"],
                            "factors": {f: float(params[f]) for f in FACTORS}})
    return out


def references(cfg, shape):
    """{rig: {point: [aor_deg of each seed]}} of the paper-size reference runs of `shape` (reference_runs)."""
    out = {}
    for run in reference_runs(cfg, shape):
        out.setdefault(run["rig"], {}).setdefault(run["point"], []).append(run["aor_deg"])
    return out
