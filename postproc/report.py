"""`./study report`: results/<profile>/report/index.html (self-contained: inline CSS, PNG figures
beside it, no JavaScript, no network) and report/summary.json, read from a results folder.

Every number shown is read from the pipeline's files (runs.csv, cost.csv, design.csv,
analysis/*, validation/*, run folders) or from the config; the paper's and the lab's values
come from [paper_dem] and [lab] and are labelled as such. A part whose input files are absent
is replaced by a note naming them ("validation not run" without validation/validation.json).

summary.json: profile, config_hash, generated (ISO date), best_shape, optimum {cc_stat, cc_roll,
ca_stat, ca_roll}, optimum_method, optimum_desirability (null when neither meta-model has a term),
responses_without_terms, metamodels {bucket|anchor: {terms, r2, rmse, cv_rmse}},
verification {bucket_aor_deg, bucket_rel_err_pct, anchor_aor_deg, anchor_rel_err_pct},
validation {mass_flow_kg_s {rpm}, mass_flow_rel_err_pct {rpm}, pile_aor_deg {rpm: {pile kg}},
pile_rel_err_pct {rpm: {pile kg}}, mass_flow_ratio_450_250}, validation_run (bool), scale {rig:
{setting: [paper, used]}}, cpu_h {doe, validation, n_validation}, total_cpu_h, versions {runs,
report}, figures [PNG names]. Values absent from the inputs are null.
"""
import html
import math
from datetime import datetime
from functools import partial
from pathlib import Path

import meshio
import numpy as np
import pandas as pd

from doe.design import TESTS
from postproc import analysis, angles, figures
from studylib import config, runio

RIGS = ("bucket", "anchor", "auger")
MSE = {"bucket": ("mse_mm2", "mm²"), "anchor": ("mse_deg2", "deg²")}
FILES = {"runs": "runs.csv", "cost": "cost.csv", "design": "design.csv", "errors": "analysis/mse.csv",
         "shapes": "analysis/shapes.csv", "profiles": "analysis/profiles.csv",
         "metamodels": "analysis/metamodels.json", "optimum": "analysis/optimum.json",
         "validation": "validation/validation.json"}
CSS = """body{font-family:sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.6em 0 1.4em}th,td{border:1px solid #bbb;padding:.2em .6em;text-align:right}
th{background:#eee}td:first-child,th:first-child{text-align:left}
caption{text-align:left;font-weight:bold;padding:.3em 0}
.note{background:#fff4d6;padding:.4em .8em;border-left:4px solid #e0a800}img{max-width:100%}
figure{margin:1.5em 0}figcaption{font-size:.9em;color:#444}"""


class Missing(Exception):
    """Input files of a report part are absent; the message names them."""


def _read(path):
    """DataFrame (.csv) or dict (.json) from path; None if the file is absent."""
    if not path.is_file():
        return None
    return pd.read_csv(path) if path.suffix == ".csv" else runio.read_json(path)


class Study:
    """A results folder (root = results/<profile>), its parsed FILES and the config."""

    def __init__(self, cfg, root):
        self.cfg, self.root, self.profile = cfg, Path(root), Path(root).name
        if self.profile not in cfg["profiles"]:
            raise ValueError(f"{self.root}: folder name {self.profile!r} is not a profile of the config")
        self.files = {name: _read(self.root / rel) for name, rel in FILES.items()}
        if self.files["runs"] is None:
            raise FileNotFoundError(f"{self.root / FILES['runs']} not found: run and collect the DOE first")

    def need(self, name):
        """The parsed file `name` of FILES; raises Missing if it is absent."""
        if self.files[name] is None:
            raise Missing("validation not run" if name == "validation" else f"{FILES[name]} not found")
        return self.files[name]

    def run_file(self, entry, name):
        """Path of file `name` in the run folder of a validation.json entry; raises Missing if absent."""
        path = self.root / entry["run_dir"] / name
        if not path.is_file():
            raise Missing(f"{path.relative_to(self.root)} not found")
        return path


def _try(fn, *args):
    """fn(*args), or the Missing exception raised when its input files are absent."""
    try:
        return fn(*args)
    except Missing as e:
        return e


# ------------------------------------------------------------------ HTML pieces
def esc(text):
    """HTML-escaped text."""
    return html.escape(str(text))


def fmt(x, spec=".4g"):
    """A value as table text: 'n/a' for None or NaN, integers and numbers >= 1e4 in full,
    lists joined by commas, other numbers with `spec`."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, (list, tuple)):
        return ", ".join(fmt(v, spec) for v in x)
    if isinstance(x, (int, np.integer)) or abs(x) >= 1e4:
        return f"{x:.0f}"
    return format(x, spec)


def pm(mean, sd):
    """'mean ± sd' as text."""
    return f"{fmt(mean)} ± {fmt(sd)}"


def table(header, rows, caption=None):
    """An HTML table; cells are text or numbers (shown with fmt), all escaped."""
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{esc(c if isinstance(c, str) else fmt(c))}</td>" for c in row)
                   + "</tr>\n" for row in rows)
    return f"<table>{cap}\n<tr>{head}</tr>\n{body}</table>\n"


def para(text, note=False):
    """An escaped paragraph; note=True highlights it."""
    return f"<p{' class=note' if note else ''}>{esc(text)}</p>\n"


def bullets(items):
    """An escaped bullet list."""
    return "<ul>\n" + "".join(f"<li>{esc(i)}</li>\n" for i in items) + "</ul>\n"


def section(title, render, study):
    """<section> with render(study)'s HTML, or a note when its inputs are missing."""
    body = _try(render, study)
    return f"<section>\n<h2>{esc(title)}</h2>\n" + (
        para(f"Not available: {body}.", note=True) if isinstance(body, Missing) else body) + "</section>\n"


def terms_text(terms):
    """Meta-model terms as text."""
    return ", ".join(terms) if terms else "none (intercept only)"


# ------------------------------------------------------------------ read helpers
def shape_scales(cfg):
    """{test: (error scale, label)} of the shape rule, for Fig. 8's reference lines."""
    _, scale = analysis.shape_rule(cfg)
    return {"bucket": (scale["bucket"], f"lab mean height band {scale['bucket']:g} mm"),
            "anchor": (scale["anchor"], f"lab AOR sd {scale['anchor']:g}°")}


def provenance(study):
    """{run_id, versions} of the first run with a params.json, and the config hashes of all runs."""
    first, hashes = None, set()
    for run_id in study.files["runs"]["run_id"]:
        path = study.root / "runs" / run_id / "params.json"
        if path.is_file():
            params = runio.read_json(path)
            hashes.add(params["config_hash"])
            first = first or {"run_id": run_id, "versions": params["versions"]}
    return {**(first or {"run_id": None, "versions": {}}), "config_hashes": sorted(hashes)}


def cpu_hours(study):
    """{doe: CPU h of runs.csv, validation: CPU h of the validation runs' result.json, n_validation}."""
    v = study.files["validation"]
    entries = [*v["verification"].values(), *v["auger"].values()] if v else []
    results = [study.root / e["run_dir"] / "result.json" for e in entries]
    found = [runio.read_json(p)["cpu_s"] / 3600.0 for p in results if p.is_file()]
    return {"doe": float(study.files["runs"]["cpu_h"].sum()), "validation": float(sum(found)),
            "n_validation": len(found)}


def particles(path):
    """(centres [m] (n, 3), radii [m]) of a VTK point cloud with point_data 'radius'."""
    mesh = meshio.read(path)
    return np.asarray(mesh.points, float), np.asarray(mesh.point_data["radius"], float)


# ------------------------------------------------------------------ sections
def scale_statement(cfg, profile, notes):
    """One sentence saying whether (and how) the profile's runs are reduced from the paper's."""
    prof, paper = cfg["profiles"][profile], cfg["profiles"]["paper"]
    design = (f"{prof['doe_points']} design points x shapes {prof['shapes']} "
              f"(paper: {paper['doe_points']} x {paper['shapes']})")
    changed = sum(map(len, notes.values()))
    if changed or prof["doe_points"] != paper["doe_points"] or prof["shapes"] != paper["shapes"]:
        return (f"REDUCED RUNS: profile '{profile}' changes {changed} rig settings from the paper's rigs"
                f"{' (below)' if changed else ''} and uses {design}. Its numbers show the method at this scale; "
                "they do not reproduce the paper's full-size results.")
    return f"Full-size rigs as in the paper; {design}."


def header(study, info):
    """Study, profile, scale-downs, config hash, software versions, CPU time and date (info: build_report)."""
    cfg, profile = study.cfg, study.profile
    prov, cpu, versions = info["provenance"], info["cpu_h"], info["versions"]
    notes = {rig: config.scale_notes(cfg, rig, profile) for rig in RIGS}
    hashes = ", ".join(prov["config_hashes"]) or "n/a"
    if prov["config_hashes"] not in ([], [cfg["_hash"]]):
        hashes += f" (NOT the config of this report, {cfg['_hash']})"
    facts = [("Profile", f"{profile}: {cfg['profiles'][profile]['description']}"),
             ("Config", f"{cfg['_path']} (sha256 {cfg['_hash']})"), ("Config of the runs", hashes),
             ("CPU time, all runs", f"{fmt(cpu['doe'] + cpu['validation'])} h ({len(study.files['runs'])} DOE runs "
                                    f"{fmt(cpu['doe'])} h; {cpu['n_validation']} validation runs "
                                    f"{fmt(cpu['validation'])} h)"),
             ("Report date", info["generated"])]
    scale = [(rig, key, fmt(a), fmt(b)) for rig, n in notes.items() for key, (a, b) in n.items()]
    names = list(dict.fromkeys([*versions["runs"], *versions["report"]]))
    return (f"<h1>{esc(cfg['study']['name'])}</h1>\n" + para(f"Reproduces: {cfg['study']['paper']}")
            + table(["Item", "Value"], facts)
            + para(scale_statement(cfg, profile, notes), note=bool(scale))
            + (table(["Rig", "Setting", "Paper rig", f"Profile {profile}"], scale, "Scale-downs of this profile")
               if scale else "")
            + table(["Package", f"DEM runs (params.json of {prov['run_id']})", "Analysis and report"],
                    [(n, versions["runs"].get(n, "n/a"), versions["report"].get(n, "n/a")) for n in names],
                    "Software versions"))


def open_numbers(study):
    """The numbers the paper leaves open: what we chose, and what our fills reached."""
    cfg, runs = study.cfg, study.files["runs"]
    lab_csv, kernel = cfg["lab"]["bucket_profile_csv"], cfg["kernel"]
    comment = " ".join(line.lstrip("# ").strip() for line in config.data_path(cfg, lab_csv).read_text().splitlines()
                       if line.startswith("#"))
    bounds = ", ".join(f"{f} {fmt(lo)}–{fmt(hi)}" for f, (lo, hi) in cfg["doe"]["bounds"].items())
    restitution = "; ".join(f"{pair} {fmt(p['restitution_measured'])} measured vs {fmt(p['restitution'])} in the DEM"
                            for pair, p in cfg["pairs"].items())
    fills = runs.groupby(["test", "shape"])["fill_bulk_density_kg_m3"].agg(["size", "mean", "min", "max"])
    items = [f"Lab bucket profile ({lab_csv}, lab mean AOR {fmt(cfg['lab']['bucket_aor_deg'])}°): {comment}",
             f"DOE bounds: {bounds} ({cfg['doe']['source']}). The paper does not state the corn-acrylic "
             "bounds (ca_stat, ca_roll); those are assumed.",
             f"Bulk density: {fmt(kernel['loose_fill_bulk_density_kg_m3'])} kg/m³ for the loose rig fills "
             f"(paper, §Bucket-discharged AOR test) vs {fmt(kernel['bulk_density_kg_m3'][0])} kg/m³ in the paper's "
             "Table 1 (3 kg bucket); the fill densities our runs reached are in the table below.",
             f"Particle density: {fmt(cfg['materials']['corn']['density_kg_m3'])} kg/m³ in the DEM "
             f"({cfg['materials']['corn']['source']}) vs {fmt(kernel['particle_density_kg_m3'][0])} kg/m³ measured "
             "(paper Table 1).",
             f"Coefficient of restitution, drop test vs paper Table 2 (the DEM uses Table 2): {restitution}.",
             f"Particle density used by this profile: {cfg['profiles'][study.profile]['particle_density']} "
             "(profiles.*.particle_density; 'adjusted' = from ./study density, table below when it ran)."]
    out = bullets(items) + table(
        ["Test", "Shape", "Runs", "Mean fill density (kg/m³)", "Min", "Max"],
        [(t, s, int(r["size"]), r["mean"], r["min"], r["max"]) for (t, s), r in fills.iterrows()],
        "Bulk density of the rig fills reached (runs.csv fill_bulk_density_kg_m3)")
    adjusted = study.root / "density" / "density.json"
    if adjusted.is_file():
        rows = [(s, d["table3_particle_density_kg_m3"], d["table3_fill_bulk_density_kg_m3"], d["target_bulk_density_kg_m3"],
                 d["adjusted_particle_density_kg_m3"], d["adjusted_fill_bulk_density_kg_m3"])
                for s, d in runio.read_json(adjusted).items()]
        out += table(["Shape", "Particle density, T3 (kg/m³)", "Fill reached (kg/m³)", "Target (kg/m³)",
                      "Adjusted particle density (kg/m³)", "Fill reached with it (kg/m³)"], rows,
                     "Particle-density adjustment (./study density, density/density.json)")
    return out


def materials(study):
    """Config materials and interaction pairs."""
    cfg = study.cfg
    return (table(["Material", "Density (kg/m³)", "Shear modulus (MPa)", "Poisson's ratio (-)", "Source"],
                  [(name, m["density_kg_m3"], m["shear_modulus_pa"] / 1e6, m["poisson"], m["source"])
                   for name, m in cfg["materials"].items()], "Materials (config [materials])")
            + table(["Pair", "Static friction (-)", "Rolling friction (-)", "Restitution, DEM (-)",
                     "Restitution, measured (-)", "Source"],
                    [(pair, p["static"], p["rolling"], p["restitution"], p["restitution_measured"], p["source"])
                     for pair, p in cfg["pairs"].items()], "Interaction parameters (config [pairs])"))


def design(study):
    """Design size and CPU hours per simulation by test and shape."""
    cfg, runs, cost = study.cfg, study.files["runs"], study.need("cost")
    points, prof = len(study.need("design")), cfg["profiles"][study.profile]
    planned = points * len(prof["shapes"]) * len(TESTS)
    return (para(f"{points} design points (design.csv), shapes {sorted(runs['shape'].unique().tolist())}, "
                 f"{len(runs)} finished runs of {planned} planned (runs.csv).")
            + table(["Test", "Shape", "Runs", "CPU h per simulation", "CPU h of the shared fill", "CPU h total"],
                    [(r.test, int(r.shape), int(r.runs), r.cpu_h_mean, getattr(r, "fill_cpu_h", 0.0), r.cpu_h_total)
                     for r in cost.itertuples()], "CPU time per simulation (cost.csv)")
            + para(f"Paper: {fmt(cfg['paper_dem']['h_per_simulation_1_sphere'])} h per simulation for the "
                   "1-sphere model; 5- and 13-sphere bucket runs about twice and three times the 2-sphere effort."))


def shapes_section(study):
    """shapes.csv, the rule used and the best shape."""
    shapes, cfg = study.need("shapes"), study.cfg
    rule, _ = analysis.shape_rule(study.cfg)
    best = int(shapes.loc[shapes["best"], "shape"].iloc[0])
    rows = [(figures.shape_name(r["shape"]), r["bucket_p20"], r["bucket_p50"], r["anchor_p20"], r["anchor_p50"],
             r["bucket_cpu_h_per_sim"], r["anchor_cpu_h_per_sim"], r["score"], "best" if r["best"] else "")
            for _, r in shapes.iterrows()]
    return (table(["Shape", "Bucket P20 height error (mm)", "Bucket P50 (mm)", "Anchor P20 angle error (deg)",
                   "Anchor P50 (deg)", "Bucket CPU h/sim", "Anchor CPU h/sim", "Score (-)", ""],
                  rows, "Shape comparison (analysis/shapes.csv; all percentiles in Figure 3)")
            + para(f"Rule (postproc/analysis.py): {rule}")
            + para(f"Best shape: {best} ({figures.shape_name(best)}). "
                   f"Paper: {figures.shape_name(cfg['paper_dem']['best_shape'])}."))


def metamodels_section(study):
    """Per test, the best shape's stepwise meta-model beside the paper's."""
    cfg, best = study.cfg, str(study.need("optimum")["best_shape"])
    models, paper_shape = study.need("metamodels")[best], cfg["paper_dem"]["best_shape"]
    out = para("Coefficients are in coded units: each factor scaled to -1..+1 over its DOE bounds.")
    for test in TESTS:
        m, p, unit = models[test], cfg["paper_dem"][f"{test}_metamodel"], MSE[test][1]
        out += table(["Term", f"Coefficient ({unit})", "p-value"],
                     [(t, c, m["pvalues"][t]) for t, c in m["coefficients"].items()],
                     f"{test.capitalize()} MSE meta-model of shape {best}: coefficients")
        out += table(["", f"Ours (shape {best})", f"Paper (shape {paper_shape})"],
                     [("Terms", terms_text(m["terms"]), terms_text(p["terms"])), ("R²", m["r2"], p["r2"]),
                      (f"RMSE ({unit})", m["rmse"], p["rmse"]), (f"CV RMSE ({unit})", m["cv_rmse"], "not given"),
                      ("Runs fitted", m["n"], cfg["profiles"]["paper"]["doe_points"])],
                     f"{test.capitalize()} MSE meta-model: ours vs the paper's")
    return out


def optimum_section(study):
    """analysis/optimum.json vs the paper's Table 2."""
    o, cfg = study.need("optimum"), study.cfg
    paper = cfg["paper_dem"]["optimum"]
    pred = o["predicted_mse"]
    header = ["Factor", f"Ours (shape {o['best_shape']})", f"Paper Table 2 (shape {cfg['paper_dem']['best_shape']})"]
    return (table(header, [(f, x, paper[f]) for f, x in o["optimum"].items()], "Calibrated friction coefficients")
            + para(f"Method: {o['method']} ({o['n_random']} random points, seed {o['seed']}). Predicted MSE there: "
                   f"bucket {fmt(pred['mse_mm2'])} mm², anchor {fmt(pred['mse_deg2'])} deg²; "
                   f"desirability D = {fmt(o['desirability'])}."
                   + "".join(f" The {r} meta-model selected no term: its desirability is constant, so it does not "
                             f"steer the optimum." for r in o.get("responses_without_terms", []))))


def verification_section(study):
    """Bucket and anchor AOR of the runs at the optimum vs lab and paper."""
    v, o = study.need("validation"), study.files["optimum"]
    at = ", ".join(f"{f} = {fmt(x)}" for f, x in v["optimum"].items())
    rows = [(test, e["aor_deg"], pm(e["lab_deg"], e["lab_sd_deg"]), e["paper_dem_deg"], e["rel_err_pct"],
             e["paper_rel_err_pct"], f"{fmt(e[MSE[test][0]])} {MSE[test][1]}")
            for test, e in v["verification"].items()]
    stale = o is not None and not np.allclose([o["optimum"][f] for f in v["optimum"]], list(v["optimum"].values()))
    return ((para("The verification runs were made at another optimum than analysis/optimum.json: "
                  "re-run ./study validate.", note=True) if stale else "")
            + table(["Test", "Ours AOR (deg)", "Lab mean ± sd (deg)", "Paper DEM (deg)", "Our rel. error (%)",
                     "Paper rel. error (%)", "Our MSE"], rows, f"Verification: shape {v['shape']} at {at}"))


def validation_section(study):
    """Auger mass flow, Table-4 pile angles and the 450/250 rpm ratio."""
    v, lab = study.need("validation"), study.cfg["lab"]
    aug = dict(sorted(v["auger"].items(), key=lambda kv: float(kv[0])))
    flow = [(rpm, a["mass_flow_kg_s"], pm(a["lab_kg_s"], a["lab_sd_kg_s"]), a["paper_dem_kg_s"], a["rel_err_pct"],
             a["mass_flow_r2"], lab["mass_flow_r2"][rpm], a["capacity_estimate_kg_s"], a["volumetric_efficiency"])
            for rpm, a in aug.items()]
    piles = [(float(m), rpm, a["lab_pile_aor_deg"].get(m), a["paper_pile_aor_deg"].get(m), a["pile_aor_deg"][m],
              a["pile_rel_err_pct"].get(m)) for rpm, a in aug.items() for m in sorted(a["pile_aor_deg"], key=float)]
    r = v["ratio_450_250"]
    return (table(["Auger speed (rpm)", "Ours (kg/s)", "Lab mean ± sd (kg/s)", "Paper DEM (kg/s)",
                   "Our rel. error (%)", "Our fit R²", "Lab fit R²", "Analytic capacity estimate (kg/s)",
                   "Volumetric efficiency (-)"],
                  flow, "Steady-state mass flow through the auger")
            + table(["Pile mass (kg)", "Auger speed (rpm)", "Test", "Paper DEM", "Ours", "rel. error (%)"], piles,
                    "Angle of repose (deg) of the pile on the steel plate, laid out as paper Table 4 "
                    "(Test = lab, Paper DEM = the paper's DEM, rel. error = ours vs Test)")
            + table(["", "Ours", "Lab", "Paper DEM"],
                    [("Mass flow ratio 450/250 rpm", r["ours"], r["lab"], r["paper_dem"])], "Mass flow ratio"))


SECTIONS = (("Numbers the paper leaves open", open_numbers), ("Materials and parameters", materials),
            ("Design of experiments", design), ("Shape comparison", shapes_section),
            ("Meta-models of the best shape", metamodels_section), ("Optimum vs paper Table 2", optimum_section),
            ("Verification at the optimum", verification_section), ("Validation: grain auger", validation_section))


# ------------------------------------------------------------------ figures
def _fig_mse(test, study, path):
    errors = study.need("errors")
    return figures.mse_by_shape(errors[errors["test"] == test], test, path)


def _fig_percentiles(study, path):
    return figures.error_percentiles(study.need("shapes"), shape_scales(study.cfg), path)


def _fig_profiles(study, path):
    return figures.prediction_profiles(study.need("profiles"), study.need("optimum")["optimum"],
                                       study.cfg["paper_dem"]["optimum"], path)


def _fig_bucket(study, path):
    entry = study.need("validation")["verification"]["bucket"]
    return figures.bucket_profile(pd.read_csv(study.run_file(entry, "profile.csv")), entry, path)


def _fig_anchor(study, path):
    entry = study.need("validation")["verification"]["anchor"]
    centers, radii = particles(study.run_file(entry, "particles.vtk"))
    return figures.anchor_heap(centers * 1e3, radii * 1e3, entry, path)


def _fig_auger(study, path):
    series = {rpm: {**runio.read_json(study.run_file(a, "result.json")), "lab_kg_s": a["lab_kg_s"]}
              for rpm, a in study.need("validation")["auger"].items()}
    return figures.auger_mass(series, path)


def pile_curves(study, entry):
    """{label: (radius_mm, height_mm)} per pile snapshot of one auger run; the plate top is the
    lowest sphere bottom, the axis the mass-weighted centroid (postproc.angles.pile_angle).
    Pile masses are matched as numbers."""
    ours, lab = ({float(k): a for k, a in entry[key].items()} for key in ("pile_aor_deg", "lab_pile_aor_deg"))
    curves = {}
    for mass, name in runio.read_json(study.run_file(entry, "result.json"))["pile_snapshots"].items():
        c, r = particles(study.run_file(entry, name))
        fit = angles.pile_angle(c, r, floor=float(np.min(c[:, 2] - r)))["fit"]
        m = float(mass)
        label = f"{fmt(m)} kg: ours {fmt(ours.get(m), '.1f')}°, lab {fmt(lab.get(m), '.1f')}°"
        curves[label] = (fit["s"] * 1e3, fit["h"] * 1e3)
    return curves


def _fig_piles(study, path):
    auger = study.need("validation")["auger"]
    return figures.pile_profiles({rpm: pile_curves(study, a) for rpm, a in auger.items()}, path)


FIGURES = (
    ("fig1_bucket_mse.png", "MSE of every bucket run (eq. 1) per design point, one panel per shape (cf. paper Fig. 6).",
     partial(_fig_mse, "bucket")),
    ("fig2_anchor_mse.png", "MSE of every anchor run (eq. 2) per design point, one panel per shape (cf. paper Fig. 7).",
     partial(_fig_mse, "anchor")),
    ("fig3_error_percentiles.png", "Percentiles of (a) the mean height error, bucket, and (b) the mean angle error, "
     "anchor, per shape, with the lab band the shape rule uses (cf. paper Fig. 8).", _fig_percentiles),
    ("fig4_prediction_profiles.png", "Meta-model predictions and desirability along each factor through the "
     "desirability optimum; our reported optimum and the paper's Table 2 values marked (cf. paper Fig. 9).",
     _fig_profiles),
    ("fig5_bucket_profile.png", "Verification bucket run at the optimum: height profile vs the lab profile.",
     _fig_bucket),
    ("fig6_anchor_heap.png", "Verification anchor run at the optimum: side views of the heap with the four measured "
     "angles.", _fig_anchor),
    ("fig7_auger_mass.png", "Auger: discharged mass against time per speed, our fitted mass flow over the fit window "
     "and the lab mass flow as a slope.", _fig_auger),
    ("fig8_pile_profiles.png", "Auger: pile profiles on the steel plate per speed, one curve per pile mass.",
     _fig_piles),
)


def draw_figures(study, outdir):
    """[(file name or None, caption, reason not drawn or None)] for FIGURES, drawn into outdir."""
    drawn = []
    for name, caption, draw in FIGURES:
        (outdir / name).unlink(missing_ok=True)
        path = _try(draw, study, outdir / name)
        drawn.append((None, caption, str(path)) if isinstance(path, Missing) else (path.name, caption, None))
    return drawn


def figures_section(drawn):
    """<section> of the figures; a note for each one not drawn."""
    out = "<section>\n<h2>Figures</h2>\n"
    for k, (name, caption, reason) in enumerate(drawn, 1):
        out += (para(f"Figure {k} not drawn ({reason}): {caption}", note=True) if name is None else
                f"<figure><img src=\"{esc(name)}\" alt=\"Figure {k}\">"
                f"<figcaption>Figure {k}. {esc(caption)}</figcaption></figure>\n")
    return out + "</section>\n"


# ------------------------------------------------------------------ summary and entry point
def _verification_summary(v):
    """Verification AOR and relative errors; nulls without validation."""
    ver = v["verification"] if v else {t: {} for t in TESTS}
    return {f"{t}_{k}": ver[t].get(k) for t in TESTS for k in ("aor_deg", "rel_err_pct")}


def _validation_summary(study):
    """Auger mass flow and pile angles per rpm (and pile mass); nulls without validation."""
    v = study.files["validation"]
    if v is None:
        masses = [f"{m:.6g}" for m in config.rig_values(study.cfg, "auger", study.profile)["pile_masses_kg"]]
        aug = {rpm: {"pile_aor_deg": dict.fromkeys(masses), "pile_rel_err_pct": dict.fromkeys(masses)}
               for rpm in study.cfg["lab"]["mass_flow_kg_s"]}
    else:
        aug = v["auger"]
    return {"mass_flow_kg_s": {r: a.get("mass_flow_kg_s") for r, a in aug.items()},
            "mass_flow_rel_err_pct": {r: a.get("rel_err_pct") for r, a in aug.items()},
            "pile_aor_deg": {r: a["pile_aor_deg"] for r, a in aug.items()},
            "pile_rel_err_pct": {r: a["pile_rel_err_pct"] for r, a in aug.items()},
            "mass_flow_ratio_450_250": v["ratio_450_250"]["ours"] if v else None}


def summary(study, info, drawn):
    """The summary.json dict (schema in the module docstring; info: build_report)."""
    o, mm = study.files["optimum"], study.files["metamodels"]
    models = mm[str(o["best_shape"])] if o and mm else {}
    return {"profile": study.profile, "config_hash": study.cfg["_hash"],
            "generated": info["generated"],
            "best_shape": o["best_shape"] if o else None,
            "optimum": o["optimum"] if o else dict.fromkeys(study.cfg["doe"]["bounds"]),
            "optimum_method": o["method"] if o else None,
            "optimum_desirability": o["desirability"] if o else None,
            "responses_without_terms": o.get("responses_without_terms", []) if o else [],
            "metamodels": {t: {k: models.get(t, {}).get(k) for k in ("terms", "r2", "rmse", "cv_rmse")} for t in TESTS},
            "verification": _verification_summary(study.files["validation"]),
            "validation": _validation_summary(study),
            "validation_run": study.files["validation"] is not None,
            "scale": {rig: config.scale_notes(study.cfg, rig, study.profile) for rig in RIGS},
            "cpu_h": info["cpu_h"], "total_cpu_h": info["cpu_h"]["doe"] + info["cpu_h"]["validation"],
            "versions": info["versions"],
            "figures": [name for name, _, _ in drawn if name]}


def build_report(cfg, root):
    """Write root/report/index.html (PNG figures beside it) and root/report/summary.json for the
    results folder root = results/<profile>; return the path of index.html."""
    study = Study(cfg, root)
    out = study.root / "report"
    out.mkdir(parents=True, exist_ok=True)
    prov = provenance(study)
    info = {"provenance": prov, "cpu_h": cpu_hours(study), "generated": datetime.now().isoformat(timespec="seconds"),
            "versions": {"runs": prov["versions"], "report": runio.versions()}}
    drawn = draw_figures(study, out)
    body = header(study, info) + "".join(section(t, fn, study) for t, fn in SECTIONS)
    page = (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{esc(cfg['study']['name'])}"
            f" ({esc(study.profile)})</title>\n<style>{CSS}</style></head>\n<body>\n{body}{figures_section(drawn)}"
            "</body></html>\n")
    path = out / "index.html"
    path.write_text(page, encoding="utf-8")
    runio.write_json(out / "summary.json", summary(study, info, drawn))
    return path
