"""The report's sections: each renders HTML from a report_data.ReportInputs (SECTIONS, in page order)."""

from core import config
from core.jsonio import read_json
from core.names import SCALED_RIGS, TESTS
from measure import massflow
from postproc import analysis, figures, table4
from postproc.html import bullets, esc, fmt, para, pm, table
from postproc.report_data import Missing, attempt
from postproc.report_headline import cost_text

MSE = {"bucket": ("mse_mm2", "mm²"), "anchor": ("mse_deg2", "deg²")}

def section(title, render, study):
    """<section> with render(study)'s HTML, or a note when its inputs are missing."""
    body = attempt(render, study)
    return f"<section>\n<h2>{esc(title)}</h2>\n" + (
        para(f"Not available: {body}.", note=True) if isinstance(body, Missing) else body) + "</section>\n"

def terms_text(terms):
    """Meta-model terms as text."""
    return ", ".join(terms) if terms else "none (intercept only)"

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
    notes = {rig: config.scale_notes(cfg, rig, profile) for rig in SCALED_RIGS}
    hashes = ", ".join(prov["config_hashes"]) or "n/a"
    if prov["config_hashes"] not in ([], [cfg["_hash"]]):
        hashes += f" (NOT the config of this report, {cfg['_hash']})"
    facts = [("Profile", f"{profile}: {cfg['profiles'][profile]['description']}"),
             ("Config", f"{cfg['_path']} (sha256 {cfg['_hash']})"), ("Config of the runs", hashes),
             ("CPU time, all runs", f"{fmt(cpu['doe'] + cpu['validation'])} h ({len(study.files['runs'])} DOE runs "
                                    f"{fmt(cpu['doe'])} h; {cpu['n_validation']} validation runs "
                                    f"{fmt(cpu['validation'])} h)"),
             ("Cost of this run", cost_text(info["cost"])),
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
    adjusted = study.paths.density_json
    if adjusted.is_file():
        rows = [(s, d["table3_particle_density_kg_m3"], d["table3_fill_bulk_density_kg_m3"], d["target_bulk_density_kg_m3"],
                 d["adjusted_particle_density_kg_m3"], d["adjusted_fill_bulk_density_kg_m3"])
                for s, d in read_json(adjusted).items()]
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
                     for pair, p in cfg["pairs"].items()], "Interaction parameters (config [pairs])")
            + para(f"Rolling friction model: {cfg['numerics']['rolling_model']} ([numerics] rolling_model; "
                   "cdt: lever = the touching sphere's radius; edem_standard: the distance from the contact "
                   "point to the kernel's centre of mass, EDEM's lever)."))

def design(study):
    """Design size and CPU hours per simulation by test and shape."""
    cfg, runs, cost = study.cfg, study.files["runs"], study.need("cost")
    points, prof = len(study.need("design")), cfg["profiles"][study.profile]
    reps = config.replicates(cfg, study.profile)
    planned = (points + reps) * len(prof["shapes"]) * len(TESTS)
    flagged = {k: int(runs[k].fillna(False).astype(bool).sum()) if k in runs else 0
               for k in ("saturated", "flank_too_short")}
    lifted = runs[runs["test"] == "anchor"] if "lift_ended_by" in runs else runs.iloc[:0]   # runs that record it
    flagged["not_free"] = int(lifted["heap_free_s"].isna().sum()) if "heap_free_s" in lifted else len(lifted)
    return (para(f"{points} design points (design.csv) and {reps} replicates at the centre of the bounds, shapes "
                 f"{sorted(runs['shape'].unique().tolist())}, {len(runs)} finished runs of {planned} planned "
                 "(runs.csv).")
            + para(f"Flagged: {flagged['saturated']} anchor runs whose heap is limited by its material (saturated) "
                   f"and {flagged['flank_too_short']} bucket runs whose flank is too short to fit; their angles are "
                   f"kept in the analysis and should not be read as angles of repose. {flagged['not_free']} anchor "
                   "runs ended their lift while the bed still touched the heap (heap_free_s empty: a larger "
                   "lift_clearance_mm would let the heap stand free before the bed is removed).",
                   note=any(flagged.values()))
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
    v = study.need("validation")            # made at the point validate takes now (doe.freshness)
    at = ", ".join(f"{f} = {fmt(x)}" for f, x in v["optimum"].items())
    rows = [(test, e["aor_deg"], pm(e["lab_deg"], e["lab_sd_deg"]), e["paper_dem_deg"], e["rel_err_pct"],
             e["paper_rel_err_pct"], f"{fmt(e[MSE[test][0]])} {MSE[test][1]}")
            for test, e in v["verification"].items()]
    return table(["Test", "Ours AOR (deg)", "Lab mean ± sd (deg)", "Paper DEM (deg)", "Our rel. error (%)",
                  "Paper rel. error (%)", "Our MSE"], rows, f"Verification: shape {v['shape']} at {at}")

def twins_text(twins):
    """The committed LIGGGHTS twins of one speed as 'mean ± sd (n seeds)', or 'none committed'."""
    if twins is None:
        return "none committed"
    return f"{pm(twins['mass_flow_kg_s'], twins['sd_kg_s'])} ({twins['n']} seed{'s' * (twins['n'] != 1)})"


def validation_section(study):
    """Auger mass flow, Table-4 pile angles and the 450/250 rpm ratio."""
    v, lab = study.need("validation"), study.cfg["lab"]
    aug = dict(sorted(v["auger"].items(), key=lambda kv: float(kv[0])))
    flow = [(rpm, a["mass_flow_kg_s"], twins_text(a["liggghts_committed"]),
             pm(a["lab_kg_s"], a["lab_sd_kg_s"]), a["paper_dem_kg_s"], a["rel_err_pct"],
             a["mass_flow_r2"], lab["mass_flow_r2"][rpm], "{:.2f}-{:.2f}".format(*a["fit_window_s"]),
             "yes" if a["steady"] else "NO (time cap)", a["capacity_estimate_kg_s"], a["volumetric_efficiency"],
             a["cpu_s"] / 3600) for rpm, a in aug.items()]
    first = next(iter(aug.values()))
    size = ("the full-size auger (§Grain auger test)" if all(a["full_size"] for a in aug.values())
            else "a REDUCED auger (scale-downs under Numbers the paper leaves open): its flow is not a validation")
    piles = [(float(m), rpm, a["lab_pile_aor_deg"].get(m), a["paper_pile_aor_deg"].get(m), a["pile_aor_deg"][m],
              a["pile_rel_err_pct"].get(m), *(a["piles"][m][k] for k in ("measured", "mass_kg", "n_kernels", "height_mm")))
             for rpm, a in aug.items() for m in sorted(a["pile_aor_deg"], key=float)]
    r = v["ratio_450_250"]
    unmatched = sorted({float(m) for a in aug.values() for m in a["pile_aor_deg"] if m not in a["lab_pile_aor_deg"]})
    pile_note = (f"Piles of {', '.join(f'{m:g}' for m in unmatched)} kg have no lab or paper value (Table 4 is at "
                 f"{', '.join(f'{float(m):g}' for m in first['lab_pile_aor_deg'])} kg): their angles and profiles "
                 "are shown, not compared." if unmatched else "")
    return (para(f"Mass flow of {size}; steady state: {first['steady_rule']}, on the 4 Hz series.")
            + table(["Auger speed (rpm)", "Ours (kg/s)", "LIGGGHTS at Table 2, committed (kg/s)", "Lab mean ± sd (kg/s)",
                     "Paper DEM (kg/s)",
                     "Our rel. error (%)", "Our fit R²", "Lab fit R²", "Fit window (s)", "Steady",
                     "Analytic capacity estimate (kg/s)", "Volumetric efficiency (-)", "CPU (h)"],
                    flow, "Steady-state mass flow through the auger")
            + table(["Pile mass (kg)", "Auger speed (rpm)", "Test", "Paper DEM", "Ours", "rel. error (%)",
                     "Measured", "Kernels at rest (kg)", "Kernels at rest", "Pile height (mm)"], piles,
                    "Angle of repose (deg) of the pile on the steel plate, laid out as paper Table 4 "
                    "(Test = lab, Paper DEM = the paper's DEM, rel. error = ours vs Test; measured as poured, "
                    "as the lab's images, or at rest: the pile closed at its mass and left to settle)")
            + (para(pile_note) if pile_note else "")
            + table(["", "Ours", "Lab", "Paper DEM"],
                    [("Mass flow ratio 450/250 rpm", r["ours"], r["lab"], r["paper_dem"])], "Mass flow ratio"))

def assumptions_section(study):
    """./study auger-assumptions: each rig assumption changed alone, mass flow at each speed, and the
    fit window measured on every run's series (massflow.refits)."""
    rows = study.need("assumptions")
    return table(["Variant", "What changes", "Speed (rpm)", "Mass flow (kg/s)", "Fit R²", "Fit",
                  f"Rule over {massflow.RULE_WINDOW_S:g} s (kg/s)", f"Last {massflow.LAST_S:g} s (kg/s)", "Lab (kg/s)",
                  "Rel. error (%)", "CPU (h)"],
                 [tuple(r) for r in rows[["variant", "what", "rpm", "mass_flow_kg_s", "r2", "fit", *massflow.REFIT_KEYS,
                                          "lab_kg_s", "rel_err_pct", "cpu_h"]].itertuples(index=False)],
                 f"./study auger-assumptions --profile {study.profile}: the auger's assumptions one at a time "
                 "(Table 2 parameters); the fit window: the same series fitted by the steady rule over shorter "
                 "windows and by a line over its last window alone (n/a: the rule never held)")

SPIN_WORDS = {"relative": "spin relative to the screw", "own": "own spin too"}


def crosscheck_section(study):
    """./study crosscheck auger: YADE beside LIGGGHTS 3.8 on the same auger and parameters."""
    c = study.need("crosscheck")

    def both(r, key, scale=1.0):
        v = r[key]
        return tuple(None if v[k] is None else v[k] * scale for k in ("yade", "liggghts"))
    rows = [(rpm, pm(r["mass_flow_kg_s"]["yade"], r["mass_flow_kg_s"]["yade_sd"]),
             pm(r["mass_flow_kg_s"]["liggghts"], r["mass_flow_kg_s"]["liggghts_sd"]), r["flow_difference_pct"],
             r["verdict"], *both(r, "mass_flow_r2"), *both(r, "n_clumps_max"), *both(r, "volumetric_efficiency"),
             *both(r, "cpu_s", 1 / 3600)) for rpm, r in c["rpm"].items()]
    sets = f", --set {' '.join(c['sets'])}" if c["sets"] else ""
    return table(["Speed (rpm)", "YADE (kg/s)", "LIGGGHTS (kg/s)", "LIGGGHTS - YADE (%)", "Verdict", "YADE R²",
                  "LIGGGHTS R²", "YADE kernels (max)", "LIGGGHTS kernels (max)", "YADE vol. eff.",
                  "LIGGGHTS vol. eff.", "YADE CPU (h)", "LIGGGHTS CPU (h)"], rows,
                 f"Code-to-code check: ./study crosscheck auger --profile {c['profile']} --shape {c['shape']} "
                 f"(seeds {c['seeds']}{sets}); mean ± seed sd. At the turning screw LIGGGHTS' rolling opposes "
                 f"each kernel's own spin, YADE's here its {SPIN_WORDS[study.cfg['numerics']['wall_spin']]} "
                 "([numerics] wall_spin)")

SECTIONS = (("Numbers the paper leaves open", open_numbers), ("Materials and parameters", materials),
            ("Design of experiments", design), ("Shape comparison", shapes_section),
            ("Meta-models of the best shape", metamodels_section), ("Optimum vs paper Table 2", optimum_section),
            ("Verification at the optimum", verification_section), ("Validation: grain auger", validation_section),
            ("Auger: YADE beside LIGGGHTS", crosscheck_section), ("Auger rig assumptions", assumptions_section),
            ("Table 4: piles from the replayed auger stream", table4.section))
