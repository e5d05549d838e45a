"""Report sections of the calibration beside the paper's method: the noise floor and the surrogates, the calibrated set, the Sobol indices, the rig check and the scale bridge,
the sequential calibration and the cost of a calibration both ways (inputs: analysis/calibration.json
and its CSVs, validation/validation.json, rig_check/rig_check.json, the reference runs in reference/,
calibrate/calibrate.json and rounds.csv, cost_estimate.json)."""
from core.names import FACTORS
from postproc.html import bullets, fmt, para, pm, table
from postproc.report_data import Missing

RESPONSE_LABEL = {"bucket_aor_deg": "bucket angle (deg)", "anchor_aor_deg": "anchor angle (deg)",
                  "bucket_mse_mm2": "bucket MSE (mm²)", "anchor_mse_deg2": "anchor MSE (deg²)"}


def calibrated_text(calibration, optimum):
    """'cc_stat 0.17 [0.12, 0.25] pinned; ...' from calibration.json and the optimum."""
    cs = calibration["calibrated_set"]
    return "; ".join(f"{f} {fmt(optimum[f], '.3g')} [{fmt(cs[f]['lo'], '.3g')}, {fmt(cs[f]['hi'], '.3g')}] "
                     f"{cs[f]['verdict']}" for f in FACTORS)


def nearest_sentence(calibration):
    """When the calibrated set is empty: the sampled set closest to both lab targets and how far off it is."""
    near = calibration.get("calibrated_set_nearest")
    if calibration["calibrated_set_size"] or not near:
        return ""
    at = ", ".join(f"{f} {fmt(near[f], '.3g')}" for f in FACTORS)
    off = "; ".join(f"{RESPONSE_LABEL[r]} {fmt(near['pred_' + r], '.3g')} (z {fmt(near['z_' + r], '+.2g')})"
                    for r in RESPONSE_LABEL if "z_" + r in near)
    return (f"No parameter set matches both lab angles within 2 combined sd. The closest sampled set ({at}) "
            f"predicts {off}; z = (predicted - lab) / combined sd. More design points near it, or "
            "./study calibrate (rounds aimed at the lab targets), can fill the set.")


def noise_section(study):
    """Noise floor per response and the surrogate families compared by k-fold CV."""
    cal, sur = study.need("calibration"), study.need("surrogates")
    rows = [(RESPONSE_LABEL[r.response], r.family, r.cv_rmse, r.noise_sd,
             (r.cv_rmse / r.noise_sd) if r.noise_sd else None, r.cv_within_2sd, r.discrepancy_sd,
             r.lack_of_fit_p_stepwise, "yes" if r.best else "") for r in sur.itertuples()]
    return (para(f"Shape {cal['shape']}: each response modelled on the design points and the replicates; the "
                 "family with the lowest CV RMSE (within 5 %, the simplest first) is used for the calibrated set, "
                 "the Sobol indices and the Pareto front. Within 2 sd: the share of out-of-fold runs within 2 sd "
                 "of their prediction (sd of the predicted mean and the replicate sd; 0.95 when the model's sd "
                 "is right); discrepancy sd: what must be added to the model's sd (in quadrature) for those "
                 "errors to be as large as its sd says, added for the chosen family (calibrated set, scale "
                 "bridge). Lack of fit: pure-error F test of the stepwise model against the replicates (small "
                 "p: the model misses structure the replicates show is not noise).")
            + table(["Response", "Family", "CV RMSE", "Replicate sd", "CV RMSE / sd", "CV within 2 sd",
                     "Discrepancy sd", "Lack-of-fit p (stepwise)", "Chosen"], rows,
                    "Surrogates compared by k-fold cross-validation"))


def calibrated_section(study):
    """The parameter sets matching both lab angles: intervals and a sentence per factor."""
    cal, opt = study.need("calibration"), study.need("optimum")
    cs = cal["calibrated_set"]
    inside = opt.get("optimum_in_calibrated_set")
    reasons = opt.get("free_factor_reasons", {})
    return (para(f"{cal['calibrated_set_size']} of the sampled parameter sets "
                 f"({fmt(100 * cal['calibrated_set_acceptance'], '.3g')} %) predict both the bucket and the anchor "
                 "angle within 2 combined sd of the lab (lab sd, replicate sd and the surrogate's sd, with the "
                 "discrepancy cross-validation shows). "
                 + (nearest_sentence(cal) or f"The desirability optimum lies {'inside' if inside else 'OUTSIDE'} "
                                              "every factor interval of the set."), note=not cal["calibrated_set_size"])
            + table(["Factor", "Optimum", "Set 2.5 %", "Set 97.5 %", "Verdict"],
                    [(f, opt["optimum"][f], cs[f]["lo"], cs[f]["hi"], cs[f]["verdict"]) for f in FACTORS],
                    "Calibrated set per factor")
            + bullets([cs[f]["text"] for f in FACTORS]
                      + [f"{f} is free at the optimum: {why}." for f, why in reasons.items()]))


def sobol_section(study):
    """First- and total-order Sobol indices per response on its chosen surrogate (SALib)."""
    sob = study.need("sobol")
    rows = [(RESPONSE_LABEL[r.response], r.factor, pm(r.S1, r.S1_conf), pm(r.ST, r.ST_conf)) for r in sob.itertuples()]
    return table(["Response", "Factor", "S1 ± 95 % half-width", "ST ± 95 % half-width"], rows,
                 "Sobol indices on the chosen surrogates (SALib, Saltelli sampling)")


VERDICT = {True: "within 2 sd", False: "BEYOND 2 sd", None: "n/a"}
BRIDGE_COLUMNS = ["Rig", "Point", "Paper rig (deg)", "Difference (deg)", "sd of the difference (deg)", "Verdict"]


def bridge_rows(entries, ours):
    """Scale-bridge rows (rig, point, ours, paper, diff, diff sd, verdict) of bridge dicts; ours: the key of our angle."""
    return [(b["rig"], b["point"], b[ours], b["paper_deg"], b["diff_deg"], b["diff_sd_deg"], VERDICT[b["within"]])
            for b in entries]


def bridge_sentence(rows, failed_check=False):
    """Whether this calibration can be read as a paper-scale one, from scale-bridge rows."""
    beyond = [f"the reduced {rig} reads {d:+.1f} deg against the paper-size rig at {point}, more than 2 sd of "
              f"the difference ({sd:.1f} deg)" for rig, point, _, _, d, sd, w in rows if w == VERDICT[False]]
    within = [f"{rig} at {point}: {d:+.1f} deg, 2 sd = {2 * sd:.1f} deg" for rig, point, _, _, d, sd, w in rows
              if w == VERDICT[True]]
    if failed_check:
        beyond.append("a reduced rig fails the rig check (verdicts above)")
    if beyond:
        return "This calibration can NOT be read as a paper-scale one: " + "; ".join(beyond) + "."
    return ("This calibration can be read as a paper-scale one: the reduced rigs agree with the paper-size "
            "references within 2 sd of the difference (" + "; ".join(within) + "; an offset smaller than 2 sd "
            "would not show).")


def bridge_para(rows, failed_check=False):
    """bridge_sentence as a paragraph, marked as a note when it says NOT."""
    text = bridge_sentence(rows, failed_check)
    return para(text, note="NOT" in text)


def rig_check_section(study):
    """Rig check verdicts and the scale bridge to the paper-scale reference runs."""
    rc = study.need("rig_check")
    rows = [(rig, point, p["mean_deg"], p["sd_deg"], p["n"], p.get("paper_deg"))
            for rig, r in rc["rigs"].items() for point, p in r["points"].items()]
    bridge = bridge_rows([{"rig": rig, "point": point, **b} for rig, r in rc["rigs"].items()
                          for point, b in r["bridge"].items()], "reduced_deg")
    verdicts = [(rig, *(str(r["verdicts"].get(k)) for k in ("monotone", "not_saturated", "tracks_paper", "pass")),
                 r.get("tracks_paper_reason")) for rig, r in rc["rigs"].items()]
    failed = not all(r["verdicts"]["pass"] for r in rc["rigs"].values())
    return (table(["Rig", "Point", "Mean (deg)", "Seed sd (deg)", "Seeds", "Paper-scale reference (deg)"], rows,
                  f"./study rig-check --profile {rc['profile']} --shape {rc['shape']} (seeds {rc['seeds']})")
            + table(["Rig", "monotone", "not_saturated", "tracks_paper", "pass", "tracks_paper: why"], verdicts,
                    "Rig-check verdicts (None: does not apply)")
            + (table(BRIDGE_COLUMNS[:2] + ["Reduced rig (deg)"] + BRIDGE_COLUMNS[2:], bridge,
                     "Scale bridge: reduced rig (mean of its seeds) beside the paper-size rig (mean of its seeds in "
                     "reference/); sd of the difference = pooled seed sd x sqrt(1/seeds + 1/paper seeds), the paper "
                     "runs' scatter taken equal to the reduced rig's") if bridge else
               para("No paper-scale reference runs in reference/ for this shape: no scale bridge.", note=True))
            + bridge_para(bridge, failed))


def design_bridge_section(study):
    """The scale bridge from this study's own design: its angle surrogates at the reference runs' parameters."""
    cal = study.need("calibration")
    if not cal.get("bridge"):
        return para("No paper-size reference runs in reference/ for the kernels of this study.", note=True)
    rows = bridge_rows(cal["bridge"], "predicted_deg")
    return (table(BRIDGE_COLUMNS[:2] + ["This profile, surrogate (deg)"] + BRIDGE_COLUMNS[2:], rows,
                  f"This profile's angle surrogates ({cal['bridge_shape']}-sphere kernel, the family best by CV) at "
                  "the parameters of the paper-size reference runs (mean of their seeds); sd of the difference = "
                  "sqrt(surrogate sd^2 + seed sd^2 / paper seeds)")
            + bridge_para(rows))


def paper_cost_text(paper):
    """The paper-scale calibration both ways (cost_estimate.json's paper_calibration) as one sentence."""
    ways = [(label, paper[key]) for label, key in (("estimated", "estimated"),
                                                   ("scaled by the paper-size reference runs", "scaled_by_reference_runs"))
            if paper[key]]
    return (f"A paper-scale {paper['shape']}-sphere calibration (both tests): "
            + "; ".join(f"{label}, Latin hypercube of {paper['lhs_points']} points {fmt(w['lhs_core_h'], '.3g')} core-h, "
                        f"./study calibrate at most {fmt(w['sequential_core_h'], '.3g')} core-h (budget "
                        f"{paper['sequential_budget']} points); wall time on N workers: "
                        + ", ".join(f"N={n}: {fmt(w['lhs_core_h'] / n, '.2g')} h vs {fmt(w['sequential_core_h'] / n, '.2g')} h"
                                    for n in paper["workers"]) for label, w in ways) + ".")


def _interval(lo, hi):
    return f"[{fmt(lo, '.3g')}, {fmt(hi, '.3g')}]"


def sequential_section(study):
    """./study calibrate's rounds beside the profile's Latin hypercube, and the cost both ways."""
    cost, cal, rounds = study.files["cost_estimate"], study.files["calibrate"], study.files["rounds"]
    if cost is None and cal is None:
        raise Missing("calibrate/calibrate.json (./study calibrate) and cost_estimate.json (./study design) not found")
    out = para(paper_cost_text(cost["paper_calibration"])) if cost else ""
    if cal is None:
        return out + para(f"No sequential calibration in this results folder: ./study calibrate --profile "
                          f"{study.profile} runs one (rounds of Gaussian-process proposals aimed at the calibrated set).",
                          note=True)
    rows = [(int(r["round"]), int(r["points"]), 100 * r["acceptance"],
             *(_interval(r[f"{f}_lo"], r[f"{f}_hi"]) for f in FACTORS),
             "yes" if r["converged"] else "") for _, r in rounds.iterrows()]
    vs = cal.get("versus_lhs")
    if vs:
        rows.append(("LHS", vs["lhs_points"], 100 * vs["lhs_set"]["acceptance"],
                     *(_interval(vs["lhs_set"]["lo"][f], vs["lhs_set"]["hi"][f]) for f in FACTORS), ""))
        n = vs["points_to_lhs_tightness"]
        verdict = (f"as tight as the {vs['lhs_points']}-point Latin hypercube's from {n} points on "
                   f"({fmt(n / vs['lhs_points'], '.2g')} of its runs)" if n else
                   f"not compared: the {vs['lhs_points']}-point Latin hypercube's set is empty (its surrogates "
                   "match no part of the box to both targets)" if vs["lhs_set"]["acceptance"] == 0 else
                   f"not yet as tight as the {vs['lhs_points']}-point Latin hypercube's")
    else:
        verdict = "no Latin hypercube of this shape in runs.csv to compare with"
    sd = ", ".join(f"{RESPONSE_LABEL[r]} {fmt(v, '.3g')}" for r, v in cal["seed_sd"].items())
    check = cal.get("set_check")
    checked = (f" Set check: {check['matched']} of {check['checked']} points drawn from the last round's set, "
               "run on both rigs at fresh seeds, match both lab bands (lab ± 2 combined sd) as run."
               if check and check["checked"] else "")
    return (out + para(f"./study calibrate, {cal['shape']}-sphere kernel: {cal['n_init']} initial points, batches "
                       f"of {cal['batch']}, {cal['points']} points ({cal['runs']} runs), "
                       f"{'converged' if cal['converged'] else 'budget spent'}; seed sd {sd}. Its calibrated set "
                       f"(GP surrogates, both angles within 2 combined sd of the lab) is {verdict}; tightness = the "
                       "share of the box the set keeps, the LHS's set made with the same surrogates and seed sd."
                       + checked)
            + table(["Round", "Points", "Set (% of box)", *FACTORS, "Converged"], rows,
                    "Calibrated set per round, [2.5 %, 97.5 %] per factor"
                    + ("; last row: the Latin hypercube of this profile" if vs else "")))


SECTIONS = (("Noise floor and surrogates", noise_section), ("Calibrated set", calibrated_section),
            ("Sensitivity: Sobol indices", sobol_section), ("Scale bridge from the design", design_bridge_section),
            ("Rig check and scale bridge", rig_check_section),
            ("Sequential calibration and the cost of a calibration", sequential_section))
