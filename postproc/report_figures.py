"""The report's figures: each drawn from a report_data.ReportInputs into a PNG (FIGURES, in page order)."""
from functools import partial

import pandas as pd

from core import names
from core.jsonio import read_json
from postproc import figures, report_paper_scale, table4
from postproc.html import esc, para
from postproc.report_data import Missing, attempt, pile_curves, run_particles, shape_scales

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
    return figures.bucket_profile(pd.read_csv(study.run_file(entry, names.PROFILE_CSV)), entry, path)

def _fig_anchor(study, path):
    entry = study.need("validation")["verification"]["anchor"]
    centers, radii = run_particles(study, entry)
    return figures.anchor_heap(centers * 1e3, radii * 1e3, entry, path)

def _fig_auger(study, path):
    series = {rpm: {**read_json(study.run_file(a, names.RESULT)), "lab_kg_s": a["lab_kg_s"]}
              for rpm, a in study.need("validation")["auger"].items()}
    return figures.auger_mass(series, path)

def _fig_piles(study, path):
    auger = study.need("validation")["auger"]
    return figures.pile_profiles({rpm: pile_curves(study, a) for rpm, a in auger.items()}, path)

def _fig_calibrated(study, path):
    opt = study.need("optimum")
    bounds = {f: tuple(b) for f, b in study.cfg["doe"]["bounds"].items()}
    return figures.calibrated_pairs(study.need("calibrated_set"), bounds, opt["optimum"], path)


def _fig_pareto(study, path):
    errors, opt = study.need("errors"), study.need("optimum")
    best = errors[errors["shape"] == opt["best_shape"]]
    design = best.pivot_table(index="point", columns="test", values="mse")
    predicted = opt["predicted_mse"]
    return figures.pareto_front(study.need("pareto"), design, (predicted.get("mse_mm2"), predicted.get("mse_deg2")),
                                path)


def _fig_flow_band(study, path):
    doc = report_paper_scale.validation(study.cfg)
    if doc is None:
        raise Missing("no committed validation across the full-size set (./study validate-set --profile paper)")
    return figures.mass_flow_band(doc, path)

def _fig_table4(study, path):
    piles = table4.silhouettes(study.cfg)
    if not piles:
        raise Missing(f"no Table 4 pile measured yet under {table4.table4_dir(study.cfg)} (./study table4)")
    return figures.table4_piles(piles, path)

def _fig_rounds(study, path):
    vs = study.need("calibrate").get("versus_lhs")
    bounds = {f: tuple(b) for f, b in study.cfg["doe"]["bounds"].items()}
    return figures.calibrate_rounds(study.need("rounds"), bounds, vs["lhs_set"] if vs else None, path)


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
    ("fig9_calibrated_set.png", "Calibrated set: 2-D projections of the parameter sets whose predicted bucket and "
     "anchor angles both match the lab within the combined uncertainty; the desirability optimum in red.",
     _fig_calibrated),
    ("fig10_pareto.png", "Pareto front of the two MSE surrogates (bucket against anchor), the design points' "
     "observed MSEs and the desirability optimum.", _fig_pareto),
    ("fig11_calibrate_rounds.png", "Sequential calibration (./study calibrate): the calibrated set's interval per "
     "factor against the points run, beside the Latin hypercube's (grey).", _fig_rounds),
    ("fig12_mass_flow_band.png", "Full-size auger across the two-fidelity calibrated set (./study validate-set): "
     "steady mass flow against speed, our band over the set's points beside the lab, the paper's EDEM, our run at "
     "Table 2 and the committed LIGGGHTS twins.", _fig_flow_band),
    ("fig13_table4_piles.png", "Table 4 piles (reference/table4, ./study table4): each measured pile's four side "
     "silhouettes and fitted flanks (the angle Table 4 gives as ours) beside a line at the lab's angle, one panel "
     "per speed and mass.", _fig_table4),
)

def draw_figures(study, outdir):
    """[(file name or None, caption, reason not drawn or None)] for FIGURES, drawn into outdir."""
    drawn = []
    for name, caption, draw in FIGURES:
        (outdir / name).unlink(missing_ok=True)
        path = attempt(draw, study, outdir / name)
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
