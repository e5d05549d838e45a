"""The report's headline ("The answer") and the summary.json keys it rests on: for a profile that
calibrates sequentially, the checked calibrated set of ./study calibrate, its set check at fresh seeds
with a 95 % interval, the validation point and the auger against the lab, the paper's method on the
same runs and the run's cost; for a Latin hypercube profile, the analysis's calibrated set beside the
desirability optimum (inputs: calibrate/calibrate.json, analysis/*, validation/*)."""
import numpy as np
from scipy.stats import binomtest

from core.names import FACTORS, TESTS
from postproc.calibrated_set import verdict
from postproc.html import bullets, fmt, para, pm
from postproc.report_calibration import (RESPONSE_LABEL, bridge_rows, bridge_sentence, calibrated_text,
                                         nearest_sentence)
from postproc.report_data import Missing


def sequential_set(cfg, cal):
    """{factor: {lo, hi, frac, verdict}} of calibrate.json's final set (the one the set check ran), or
    None when that set is empty (lo, hi null in calibrate.json)."""
    s = cal["set"]
    if any(s["lo"][f] is None or not np.isfinite(s["lo"][f]) for f in FACTORS):
        return None
    b = cfg["doe"]["bounds"]
    return {f: {"lo": s["lo"][f], "hi": s["hi"][f], "frac": s["frac"][f],
                "verdict": verdict((s["hi"][f] - s["lo"][f]) / (b[f][1] - b[f][0]))} for f in FACTORS}


def check_interval(check):
    """(k, m, lo, hi): k of m checked points matched, [lo, hi] the exact (Clopper-Pearson) 95 % interval
    on k / m; None when nothing was checked."""
    if not check or not check["checked"]:
        return None
    ci = binomtest(check["matched"], check["checked"]).proportion_ci(0.95, method="exact")
    return check["matched"], check["checked"], float(ci.low), float(ci.high)


def in_interval(cs, point):
    """Whether `point` lies inside every factor interval of cs {factor: {lo, hi}}."""
    return bool(cs) and all(cs[f]["lo"] <= point[f] <= cs[f]["hi"] for f in FACTORS)


def _set_text(cs):
    return "; ".join(f"{f} [{fmt(c['lo'], '.3g')}, {fmt(c['hi'], '.3g')}] {c['verdict']}" for f, c in cs.items())


def _auger_items(v):
    return [f"Validation, auger at {rpm} rpm: {fmt(a['mass_flow_kg_s'], '.3g')} kg/s, lab "
            f"{pm(a['lab_kg_s'], a['lab_sd_kg_s'])} kg/s ({fmt(a['rel_err_pct'], '.3g')} %), paper DEM "
            f"{fmt(a['paper_dem_kg_s'])} kg/s." for rpm, a in sorted(v["auger"].items(), key=lambda kv: float(kv[0]))]


def cost_text(c):
    """'N runs, X CPU h, wall Y h' of summary.json's cost."""
    wall = "wall time not logged (./run_all.sh logs it)" if c["wall_s"] is None else f"{fmt(c['wall_s'] / 3600, '.2f')} h wall"
    return f"{c['runs']} runs, {fmt(c['cpu_s'] / 3600, '.2f')} CPU h ({fmt(c['cpu_s'], '.0f')} CPU s), {wall}" \
        + budget_text(c.get("budget"))


def budget_text(b):
    """'; the budget: ...' of summary.json's cost.budget ('' without one)."""
    if not b:
        return ""
    ref = f"on a machine whose reference run ({b['reference_command']}) takes {fmt(b['reference_cpu_s'], '.0f')} CPU s"
    if b["wall_s_at_reference"] is None:
        return (f"; the budget ({fmt(b['wall_h'], '.3g')} h {ref}) cannot be checked: "
                f"{len(b['untimed'])} invocation(s) did not time the reference run")
    measured = ", ".join(fmt(v, ".0f") for v in b["measured"].values())
    verdict = "within" if b["within"] else "OVER"
    return (f"; {fmt(b['wall_s_at_reference'] / 3600, '.2f')} h wall {ref} (this machine's reference run: {measured} "
            f"CPU s): {verdict} the {fmt(b['wall_h'], '.3g')} h budget"
            + (f", within the {fmt(b['stretch_wall_h'], '.3g')} h stretch" if b["within_stretch"] else ""))


def sequential_headline(study, cost):
    """Headline items of a sequential calibration (calibrate.json present)."""
    cal, v, opt, point = (study.files[k] for k in ("calibrate", "validation", "optimum", "point"))
    cs = sequential_set(study.cfg, cal)
    stop = "converged" if cal["converged"] else "budget spent"
    items = [(f"Calibrated set ({cal['shape']}-sphere kernel; ./study calibrate, {cal['points']} points, "
              f"{cal['runs']} runs, {stop}; [2.5 %, 97.5 %] per factor, verdict): {_set_text(cs)}.") if cs else
             (f"The calibrated set is EMPTY after {cal['points']} points ({stop}): no part of the box matches both "
              "lab angles within the band, so nothing here is calibrated.")]
    ci = check_interval(cal.get("set_check"))
    if ci:
        k, m, lo, hi = ci
        items.append(f"Set check: {k} of {m} points drawn from the calibrated set reproduce both lab angles at fresh "
                     f"seeds (95 % interval on k/M: {fmt(lo, '.2f')}-{fmt(hi, '.2f')}; band lab ± 2 sqrt(lab sd² + "
                     "seed sd²), seed sd "
                     + ", ".join(f"{RESPONSE_LABEL[r]} {fmt(s, '.3g')}" for r, s in cal["seed_sd"].items()) + ").")
    if point and v:
        at = ", ".join(f"{f} {fmt(point['point'][f], '.3g')}" for f in FACTORS)
        ver = "; ".join(f"{t} {fmt(v['verification'][t]['aor_deg'], '.3g')}° (lab {fmt(v['verification'][t]['lab_deg'])}°)"
                        for t in TESTS)
        items.append(f"Validated at {at}: {point['rule']}. Its runs: {ver}.")
        items += _auger_items(v)
    if opt:
        inside = "inside" if in_interval(cs, opt["optimum"]) else "OUTSIDE"
        items.append("The paper's method on the same runs (stepwise MSE meta-models fitted on the sequential points, "
                     "not on a space-filling design): desirability optimum "
                     + ", ".join(f"{f} {fmt(opt['optimum'][f], '.3g')}" for f in FACTORS)
                     + f", {inside} the calibrated set's intervals.")
    items.append(f"Cost of this run: {cost_text(cost)}.")
    return items


def lhs_headline(study):
    """Headline items of a Latin hypercube profile (the analysis's calibrated set and the optimum)."""
    cal, opt, v = study.files["calibration"], study.files["optimum"], study.files["validation"]
    items = []
    if cal and opt:
        items.append(f"Calibrated parameters ({opt['best_shape']}-sphere kernel; desirability optimum, "
                     f"[2.5 %, 97.5 %] of the calibrated set, verdict): {calibrated_text(cal, opt['optimum'])}. "
                     + nearest_sentence(cal))
        noise = ", ".join(f"{RESPONSE_LABEL[r]} sd {fmt(n['sd'], '.3g')} (n = {n['n']})" for r, n in cal["noise"].items())
        miss = ", ".join(f"{RESPONSE_LABEL[r]} {fmt(s['discrepancy_sd'], '.2g')}" for r, s in cal["surrogates"].items()
                         if r.endswith("_aor_deg"))
        items.append(f"Noise floor (replicates at the design centre): {noise}. The angle surrogates' discrepancy "
                     f"(what they miss beyond their sd on runs they were not fitted to, by cross-validation): {miss}.")
    if v:
        for test in TESTS:
            e = v["verification"][test]
            items.append(f"Verification, {test}: {pm(e.get('mean_deg', e['aor_deg']), e.get('sd_deg'))}° over "
                         f"{e.get('n', 1)} seeds, lab {pm(e['lab_deg'], e['lab_sd_deg'])}°, paper DEM "
                         f"{fmt(e['paper_dem_deg'])}°.")
        items += _auger_items(v)
    if cal and cal.get("bridge"):
        items.append(f"Scale bridge (this design's {cal['bridge_shape']}-sphere surrogates at the paper-size reference runs): "
                     + bridge_sentence(bridge_rows(cal["bridge"], "predicted_deg")))
    return items


def headline(study, scale_sentence, cost):
    """The answer first (sequential_headline or lhs_headline by the profile's calibration) and what the
    reduced scale means; cost: summary.json's cost."""
    sequential = study.cfg["profiles"][study.profile]["calibration"] == "sequential" and study.files["calibrate"]
    items = sequential_headline(study, cost) if sequential else lhs_headline(study)
    if not items:
        raise Missing("analysis/calibration.json and validation/validation.json not found")
    return bullets(items) + para(scale_sentence, note=True)
