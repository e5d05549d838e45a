"""Summary of the validation runs (doe.validate): verification at the optimum and the
auger at the study speeds with relative errors beside the lab's and the paper's
numbers (§Sensitivity..., §Validation of DEM corn model, T4) -> validation/validation.json.
"""
from pathlib import Path

import numpy as np

from core import layout, names, reference, result_schema
from core.jsonio import read_json


def speeds(cfg, measured="mass_flow_kg_s"):
    """The auger speeds the lab measured `measured` at [rpm, as text]: the keys of [lab].<measured>
    (the validation's mass flow, or Table 4's pile_aor_deg), slowest first."""
    return sorted(cfg["lab"][measured], key=float)


def rel_err_pct(ours, ref):
    """100 (ours - ref) / ref, None when either is missing."""
    return None if ours is None or ref is None else 100.0 * (ours - ref) / ref


def verify_folders(root, test):
    """[run folder relative to `root`] of verify_<test> and its replicate seeds (verify_<test>_seed<k>)."""
    found = sorted(Path(root, layout.VALIDATION).glob(f"verify_{test}_seed*"))
    return [f"{layout.VALIDATION}/verify_{test}", *(f.relative_to(root).as_posix() for f in found)]


def replicates(root, folders, test):
    """[result.json] of the run `folders` (relative to `root`) of `test`, schema-checked."""
    return [result_schema.load(test, Path(root) / f / names.RESULT) for f in folders]


def spread(results, key="aor_deg"):
    """{mean_deg, sd_deg (seed-to-seed, ddof 1; None for one run), n, replicates_deg}."""
    values = [r[key] for r in results]
    return {"mean_deg": float(np.mean(values)), "sd_deg": float(np.std(values, ddof=1)) if len(values) > 1 else None,
            "n": len(values), "replicates_deg": values}


def committed_twins(cfg, profile, shape, rpm):
    """The LIGGGHTS twins of the full-size auger at `rpm` committed by ./study crosscheck (Table 2's
    parameters: <reference folder>/crosscheck/<profile>_s<shape>/liggghts_<rpm>_seed<k>/, those of the
    study's material, core.reference.usable): {mass_flow_kg_s
    (mean), sd_kg_s (None for one), n, seeds, source}, None without any. They check the model against
    another code, not the calibration, so the default run does not make them."""
    found = [f for f in sorted((layout.reference_dir(cfg) / "crosscheck" / f"{profile}_s{shape}").glob(
        f"liggghts_{rpm}_seed*")) if f.name.rsplit("seed", 1)[1].isdigit() and (f / names.RESULT).is_file()]
    flows = {f.name.rsplit("seed", 1)[1]: read_json(f / names.RESULT)["mass_flow_kg_s"]
             for f in reference.usable(cfg, found)}
    if not flows:
        return None
    v = list(flows.values())
    return {"mass_flow_kg_s": float(np.mean(v)), "sd_kg_s": float(np.std(v, ddof=1)) if len(v) > 1 else None,
            "n": len(v), "seeds": sorted(int(k) for k in flows),
            "source": f"reference/crosscheck/{profile}_s{shape}/liggghts_{rpm}_seed*: ./study crosscheck at Table 2"}


def pile_facts(piles):
    """{pile kg: {measured ("at rest": a settled pile, "as poured"), height_mm, n_kernels, mass_kg}} of an
    auger run's piles (result.json "piles"; height and mass None when no kernel was at rest)."""
    return {m: {"measured": "at rest" if "settled_s" in p else "as poured",
                "height_mm": None if p.get("height_m") is None else 1e3 * p["height_m"],
                "n_kernels": p["n_kernels"], "mass_kg": p.get("mass_kg")} for m, p in piles.items()}


def summarise(cfg, root, shape, optimum, verify=None):
    """validation.json content from the finished validation runs; verify: {test: [run folders relative
    to root]} of the verification (default: validation/verify_<test> and its seeds)."""
    root = Path(root)
    lab, paper = cfg["lab"], cfg["paper_dem"]
    verify = verify or {t: verify_folders(root, t) for t in ("bucket", "anchor")}

    def result(name, rig):
        return result_schema.load(rig, root / layout.VALIDATION / name / names.RESULT)

    bs, as_ = replicates(root, verify["bucket"], "bucket"), replicates(root, verify["anchor"], "anchor")
    b, a = bs[0], as_[0]
    verification = {
        "bucket": {"aor_deg": b["aor_deg"], "mse_mm2": b["mse_mm2"], "lab_deg": lab["bucket_aor_deg"],
                   "lab_sd_deg": lab["bucket_aor_sd_deg"], "paper_dem_deg": paper["bucket_aor_deg"],
                   "rel_err_pct": rel_err_pct(b["aor_deg"], lab["bucket_aor_deg"]),
                   "paper_rel_err_pct": paper["bucket_rel_err_pct"], "run_dir": verify["bucket"][0],
                   **spread(bs)},
        "anchor": {"aor_deg": a["aor_deg"], "aor_positions_deg": a["aor_positions_deg"], "mse_deg2": a["mse_deg2"],
                   "lab_deg": lab["anchor_aor_deg"], "lab_sd_deg": lab["anchor_aor_sd_deg"],
                   "paper_dem_deg": paper["anchor_aor_deg"],
                   "rel_err_pct": rel_err_pct(a["aor_deg"], lab["anchor_aor_deg"]),
                   "paper_rel_err_pct": paper["anchor_rel_err_pct"], "run_dir": verify["anchor"][0],
                   **spread(as_)}}
    lab_masses = [f"{m:.6g}" for m in cfg["rigs"]["auger"]["pile_masses_kg"]]
    auger = {}
    rpms = speeds(cfg)
    for rpm in rpms:
        r = result(f"auger_{rpm}", "auger")
        ours = r["pile_aor_deg"]
        lab_pile = dict(zip(lab_masses, lab["pile_aor_deg"][rpm]))
        auger[rpm] = {
            "rpm": r["rpm"], "mass_flow_kg_s": r["mass_flow_kg_s"], "mass_flow_r2": r["mass_flow_r2"],
            "fit_window_s": r["fit_window_s"], "steady": r["steady"], "steady_rule": r["steady_rule"],
            "t_end_s": r["t_end_s"], "cpu_s": r["cpu_s"],
            "full_size": not any(k.endswith("_mm") for k in r["scale"]),
            "lab_kg_s": lab["mass_flow_kg_s"][rpm], "lab_sd_kg_s": lab["mass_flow_sd_kg_s"][rpm],
            "paper_dem_kg_s": paper["mass_flow_kg_s"][rpm],
            "rel_err_pct": rel_err_pct(r["mass_flow_kg_s"], lab["mass_flow_kg_s"][rpm]),
            "capacity_estimate_kg_s": r["capacity_estimate_kg_s"], "volumetric_efficiency": r["volumetric_efficiency"],
            "pile_aor_deg": ours, "pile_masses_kg": sorted(float(m) for m in ours), "piles": pile_facts(r["piles"]),
            "lab_pile_aor_deg": lab_pile, "paper_pile_aor_deg": dict(zip(lab_masses, paper["pile_aor_deg"][rpm])),
            "pile_rel_err_pct": {m: rel_err_pct(ours.get(m), lab_pile[m]) for m in lab_masses},
            "run_dir": f"validation/auger_{rpm}", "liggghts_committed": committed_twins(cfg, root.name, shape, rpm)}
    slow, fast = rpms[0], rpms[-1]
    low, high = auger[slow]["mass_flow_kg_s"], auger[fast]["mass_flow_kg_s"]
    ratio = {"ours": high / low if low else None,
             "lab": lab["mass_flow_kg_s"][fast] / lab["mass_flow_kg_s"][slow],
             "paper_dem": (paper["mass_flow_kg_s"][fast] / paper["mass_flow_kg_s"][slow]
                           if {slow, fast} <= set(paper["mass_flow_kg_s"]) else None)}
    # ratio_450_250: the fastest over the slowest speed (450 / 250 rpm in the paper), named as before
    return {"shape": int(shape), "optimum": optimum, "verification": verification, "auger": auger,
            "ratio_450_250": ratio, "ratio_speeds_rpm": [slow, fast]}
