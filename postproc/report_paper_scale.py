"""Report section "At the paper's scale": the committed two-fidelity campaign of `./study calibrate
--profile paper --low-fidelity quick` (its calibrate.json in the study's reference folder,
paper_calibration/s<shape>/, doe.calibrate_mf.summary; read only when that folder records the study's
material, core.reference), shown in every profile's report beside that profile's own calibration.

summary.json's paper_scale (null without the campaign): shape, rounds, points (full-size points,
the committed references included), done (set check passed and set converged), forms {response:
two-fidelity form}, set {factor: {lo, hi, frac, verdict}} (2.5 / 97.5 percentiles of the set, frac
of the bound range), set_check {checked, matched, ci95 [Clopper-Pearson 95 % interval of the match
rate], passed}, table2 {in_set, within_interval {factor: bool}, <response>: {pred, sd, z}},
seed_noise {sd {response: pooled full-size seed sd, deg}, dof}, cost_core_h {high, high_runs, low,
low_runs, budget, lhs_estimate (doe.cost: the paper's 27-point LHS on both rigs)}, validation (the
full-size auger across the set: ./study validate-set's validation_set.json beside calibrate.json,
postproc.validation_set; None before it ran).
"""
from core import layout, reference
from core.jsonio import read_json
from core.names import FACTORS
from postproc.calibrated_set import verdict
from postproc.html import fmt, para, pm, table
from postproc.report_data import Missing
from postproc.validation_set import sentence

SHAPE = 2   # the campaign's kernel (the paper's chosen shape)


def campaign_file(cfg, shape=SHAPE):
    """The committed campaign's calibrate.json: <reference folder>/paper_calibration/s<shape>/calibrate.json."""
    return layout.reference_dir(cfg) / "paper_calibration" / f"s{shape}" / "calibrate.json"


def validation(cfg, shape=SHAPE):
    """The committed validation_set.json beside the campaign's calibrate.json, None without it."""
    path = campaign_file(cfg, shape).with_name(layout.VALIDATION_SET_JSON)
    return read_json(path) if path.is_file() and reference.usable(cfg, [path.parent]) else None


def summary(cfg, shape=SHAPE):
    """summary.json's paper_scale (module doc), None without the committed campaign of the study's material."""
    path = campaign_file(cfg, shape)
    if not path.is_file() or not reference.usable(cfg, [path.parent]):
        return None
    doc = read_json(path)
    s = doc["set"]
    return {"shape": doc["shape"], "rounds": doc["rounds"], "points": doc["points"], "done": doc["done"],
            "forms": doc["forms"],
            "set": {f: {"lo": s["lo"][f], "hi": s["hi"][f], "frac": s["frac"][f],
                        "verdict": verdict(s["frac"][f]) if s["frac"][f] is not None else "empty"} for f in FACTORS},
            "set_check": {k: doc["set_check"][k] for k in ("checked", "matched", "ci95", "passed")},
            "table2": doc["table2"], "seed_noise": doc["seed_noise"], "cost_core_h": doc["cost_core_h"],
            "validation": validation(cfg, shape)}


def section(study):
    """HTML of the campaign (Missing without it)."""
    doc = summary(study.cfg)
    if doc is None:
        raise Missing(f"no committed full-size campaign of the study's material ({campaign_file(study.cfg)}; "
                      "./study calibrate --profile paper "
                      "--shape 2 --low-fidelity quick)")
    rows = [(f, fmt(v["lo"], ".3g"), fmt(v["hi"], ".3g"), fmt(None if v["frac"] is None else 100 * v["frac"], ".0f"),
             v["verdict"], "yes" if doc["table2"]["within_interval"][f] else "no", doc["table2"]["point"][f])
            for f, v in doc["set"].items()]
    check, cost, t2 = doc["set_check"], doc["cost_core_h"], doc["table2"]
    ci = check["ci95"]
    noise = doc["seed_noise"]
    state = "done: set check passed and the set stopped moving" if doc["done"] else "not done yet"
    text = (f"{doc['points']} full-size points in {doc['rounds']} rounds ({state}); two-fidelity forms "
            + ", ".join(f"{r}: {f}" for r, f in doc["forms"].items())
            + f". Set check at full size: {check['matched']} of {check['checked']} points drawn from the sets match "
            "both lab bands" + (f" (95 % interval of the rate {100 * ci[0]:.0f}-{100 * ci[1]:.0f} %)" if ci else "")
            + f". The paper's Table 2 optimum is {'inside' if t2['in_set'] else 'outside'} the full-size set ("
            + ", ".join(f"{r} z = {t2[r]['z']:.2f}" for r in doc["forms"]) + "). Cost: "
            f"{cost['high']:.1f} core-h of full-size runs ({cost['high_runs']} runs, references included; budget "
            f"{fmt(cost['budget'])}) and {cost['low']:.1f} core-h of reduced-rig runs ({cost['low_runs']}), against "
            f"{cost['lhs_estimate']:.1f} core-h estimated for the paper's Latin hypercube. Full-size seed sd: "
            + (", ".join(f"{r} {sd:.2f} deg ({noise['dof'][r]} dof)" for r, sd in noise["sd"].items())
               if noise["sd"] else "not measured (no point run at 2+ seeds)") + ".")
    out = para(text) + table(["Factor", "Set lo", "Set hi", "% of range", "Verdict", "Table 2 inside", "Table 2"],
                             rows, "Full-size calibrated set (2.5-97.5 percentiles of the two-fidelity set)")
    return out + validation_html(doc["validation"])


def validation_html(v):
    """The full-size auger across the set: a sentence and a table per speed (a note before it ran)."""
    if v is None:
        return para("The full-size auger has not run across this set yet (./study validate-set --profile paper).",
                    note=True)
    rows = [(rpm, *(("-",) * 3 if s["band"] is None else (f"{s['band']['min']:.3f}-{s['band']['max']:.3f}",
                                                         pm(s["band"]["mean"], s["band"]["sd"]), s["band"]["n"])),
             fmt(s["table2_kg_s"], ".3f"), pm(s["lab_kg_s"], s["lab_sd_kg_s"]), s["paper_dem_kg_s"],
             "-" if not s["liggghts"] else pm(s["liggghts"]["mass_flow_kg_s"], s["liggghts"]["sd_kg_s"]),
             "yes" if s["lab_inside"] else f"no ({fmt(s['lab_distance_kg_s'], '.3f')} kg/s)")
            for rpm, s in v["speeds"].items()]
    return para(f"Full-size auger across the set ({v['rule']}): {sentence(v)}") + table(
        ["rpm", "Our band (kg/s)", "Mean +- sd", "Points", "Ours at Table 2", "Lab", "Paper's EDEM", "LIGGGHTS twins",
         "Lab inside"], rows, "Steady mass flow of the full-size auger across the full-size calibrated set")


SECTIONS = (("At the paper's scale", section),)
