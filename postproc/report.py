"""`./study report`: results/<profile>/report/index.html (self-contained: inline CSS, PNG figures
beside it, no JavaScript, no network) and report/summary.json, read from a results folder.

Every number shown is read from the pipeline's files (runs.csv, cost.csv, design.csv,
analysis/*, validation/*, run folders) or from the config; the paper's and the lab's values
come from [paper_dem] and [lab] and are labelled as such. A part whose input files are absent
is replaced by a note naming them ("validation not run" without validation/validation.json);
./study calibrate's calibrate/* and ./study design's cost_estimate.json feed the last section.

summary.json: profile, config_hash, generated (ISO date), best_shape, optimum {cc_stat, cc_roll,
ca_stat, ca_roll}, optimum_method, optimum_desirability (null when neither meta-model has a term),
responses_without_terms, metamodels {bucket|anchor: {terms, r2, rmse, cv_rmse}},
verification {bucket_aor_deg, bucket_rel_err_pct, anchor_aor_deg, anchor_rel_err_pct},
validation {mass_flow_kg_s {rpm}, mass_flow_rel_err_pct {rpm}, pile_aor_deg {rpm: {pile kg}},
pile_rel_err_pct {rpm: {pile kg}}, mass_flow_ratio_450_250}, validation_run (bool), sequential
{points, runs, converged, lhs_points, points_to_lhs_tightness, set_check {checked, matched, interval_95}
or null} (./study calibrate; null without it), paper_scale (the committed full-size campaign,
postproc.report_paper_scale; null without it), scale {rig: {setting: [paper, used]}}, cpu_h {doe,
validation, n_validation}, total_cpu_h, cost {cpu_s, wall_s, runs, note}, versions {runs, report},
made_from {input file: sha256, null when absent} (runs.csv, cost.csv, design.csv, analysis/*,
validation/validation.json and point.json, calibrate/calibrate.json and rounds.csv),
figures [PNG names]. A profile calibrating sequentially: calibrated_set is ./study calibrate's final
(checked) set {factor: {lo, hi, verdict}} ({} when empty), with calibrated_set_source,
validation_point (validation/point.json) and paper_method {optimum, in_calibrated_set, what}.
Values absent from the inputs are null. The report's folder is written aside and swapped in whole
(core.atomic): a failed report leaves the previous one.
"""
import shutil
from datetime import datetime
from pathlib import Path

from core import atomic, config, layout
from core.provenance import record
from core.jsonio import write_json
from core.names import SCALED_RIGS, TESTS
from core.versions import versions
from postproc.html import CSS, esc
from postproc.report_data import ReportInputs, cost, cpu_hours, provenance
from postproc.report_figures import draw_figures, figures_section
from postproc import report_calibration, report_headline, report_paper_scale
from postproc.report_sections import SECTIONS, header, scale_statement, section


def _verification_summary(v):
    """Verification AOR (the design seed's run), relative errors, mean and sd over the seeds; nulls
    without validation."""
    ver = v["verification"] if v else {t: {} for t in TESTS}
    return {f"{t}_{k}": ver[t].get(k) for t in TESTS for k in ("aor_deg", "rel_err_pct", "mean_deg", "sd_deg", "n")}


def _calibration_summary(cal):
    """summary.json keys of analysis/calibration.json: noise, surrogates, calibrated_set, sobol and
    scale_bridge (the design's surrogates at the paper-size reference runs; nulls without)."""
    if cal is None:
        return dict.fromkeys(("noise", "surrogates", "calibrated_set", "sobol", "scale_bridge"))
    return {"noise": cal["noise"], "surrogates": cal["surrogates"], "scale_bridge": {"shape": cal.get("bridge_shape"), "runs": cal.get("bridge")},
            "calibrated_set": {f: {k: c[k] for k in ("lo", "hi", "verdict")} for f, c in cal["calibrated_set"].items()},
            "sobol": {r: {f: {k: x[k] for k in ("S1", "ST")} for f, x in by.items()} for r, by in cal["sobol"].items()}}


def _rig_check_summary(rc):
    """{rig: pass} of rig_check/rig_check.json, None when the rig check has not run."""
    return None if rc is None else {rig: r["verdicts"]["pass"] for rig, r in rc["rigs"].items()}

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

def _sequential_summary(cal):
    """summary.json's sequential: ./study calibrate's points, stop, tightness against the LHS and set check
    with the 95 % interval on matched / checked (None without it)."""
    if cal is None:
        return None
    vs, check = cal.get("versus_lhs") or {}, cal.get("set_check")
    ci = report_headline.check_interval(check)
    return {"points": cal["points"], "runs": cal["runs"], "converged": cal["converged"],
            "lhs_points": vs.get("lhs_points"), "points_to_lhs_tightness": vs.get("points_to_lhs_tightness"),
            "set_check": {**{k: check[k] for k in ("checked", "matched")},
                          "interval_95": list(ci[2:]) if ci else None} if check else None}


def _sequential_keys(study):
    """summary.json keys of a sequential profile: calibrated_set (./study calibrate's checked set, {} when
    empty), the validation point and the paper's method on the same runs; {} for a Latin hypercube."""
    cal, opt = study.files["calibrate"], study.files["optimum"]
    if study.cfg["profiles"][study.profile]["calibration"] != "sequential" or cal is None:
        return {}
    cs = report_headline.sequential_set(study.cfg, cal)
    return {"calibrated_set": {f: {k: c[k] for k in ("lo", "hi", "verdict")} for f, c in (cs or {}).items()},
            "calibrated_set_source": "calibrate/calibrate.json (the final round's set, the one the set check ran)",
            "validation_point": study.files["point"],
            "paper_method": {"optimum": opt["optimum"], "in_calibrated_set": report_headline.in_interval(cs, opt["optimum"]),
                             "what": "stepwise MSE meta-models and desirability optimum fitted on the sequential "
                                     "points, not on the paper's space-filling design"} if opt else None}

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
            **_calibration_summary(study.files["calibration"]),
            "rig_check_pass": _rig_check_summary(study.files["rig_check"]),
            "sequential": _sequential_summary(study.files["calibrate"]),
            "paper_scale": report_paper_scale.summary(study.cfg),
            "scale": {rig: config.scale_notes(study.cfg, rig, study.profile) for rig in SCALED_RIGS},
            "cpu_h": info["cpu_h"], "total_cpu_h": info["cpu_h"]["doe"] + info["cpu_h"]["validation"],
            "cost": info["cost"], "versions": info["versions"], "made_from": info["made_from"],
            "figures": [name for name, _, _ in drawn if name], **_sequential_keys(study)}

def build_report(cfg, root):
    """Write root/report/index.html (PNG figures beside it) and root/report/summary.json for the
    results folder root = results/<profile>; return the path of index.html."""
    study = ReportInputs(cfg, root)
    out = atomic.aside(study.root / layout.REPORT)
    try:
        _write(cfg, study, out)
        atomic.swap_dir(out, study.root / layout.REPORT)
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return study.paths.index_html


def made_from(root):
    """summary.json's made_from: {file: sha256} of the inputs a report is made from (core.provenance)."""
    paths = layout.Paths(Path(root))
    analysis = sorted(p for p in paths.analysis.glob("*") if p.is_file())
    files = (paths.runs_csv, paths.cost_csv, paths.design_csv, *analysis, paths.validation_json, paths.point_json,
             paths.calibrate_json, paths.rounds_csv)
    return record(paths.root, [p.relative_to(paths.root) for p in files])


def _write(cfg, study, out):
    """build_report's files, written into the folder `out`."""
    prov = provenance(study)
    cpu = cpu_hours(study)
    info = {"provenance": prov, "cpu_h": cpu, "cost": cost(study, cpu),
            "generated": datetime.now().isoformat(timespec="seconds"),
            "versions": {"runs": prov["versions"], "report": versions()}, "made_from": made_from(study.root)}
    drawn = draw_figures(study, out)
    notes = {rig: config.scale_notes(cfg, rig, study.profile) for rig in SCALED_RIGS}
    answer = section("The answer", lambda st: report_headline.headline(st, scale_statement(cfg, study.profile, notes),
                                                                      info["cost"]), study)
    body = (header(study, info) + answer
            + "".join(section(t, fn, study) for t, fn in SECTIONS + report_calibration.SECTIONS
                                                 + report_paper_scale.SECTIONS))
    page = (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{esc(cfg['study']['name'])}"
            f" ({esc(study.profile)})</title>\n<style>{CSS}</style></head>\n<body>\n{body}{figures_section(drawn)}"
            "</body></html>\n")
    (out / layout.INDEX_HTML).write_text(page, encoding="utf-8")
    write_json(out / layout.SUMMARY_JSON, summary(study, info, drawn))
