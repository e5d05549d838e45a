"""`./study validate`: verification runs at the optimum (bucket, anchor) and the
auger at the study speeds, summarised with relative errors beside the lab's
and the paper's numbers (§Sensitivity..., §Validation of DEM corn model, T4).

Runs go to results/<profile>/validation/<name>/ (skipped when finished with
the same parameters); the summary to validation/validation.json.
"""
from pathlib import Path

from postproc.density import profile_density
from studylib import runio
from studylib.config import physics_hash
from studylib.params import steel_from_acrylic
from studylib.runone import run_one

RPMS = ("250", "450")


def rel_err_pct(ours, ref):
    """100 (ours - ref) / ref, None when either is missing."""
    return None if ours is None or ref is None else 100.0 * (ours - ref) / ref


def run_specs(cfg, profile, optimum, shape, seed, root):
    """{run name: (rig, explicit parameters)} of the validation runs."""
    rho = profile_density(cfg, profile, shape, root)
    base = {"profile": profile, "shape": int(shape), "seed": int(seed), **optimum,
            **({} if rho is None else {"density_kg_m3": rho})}
    specs = {"verify_bucket": ("bucket", base), "verify_anchor": ("anchor", base)}
    steel = steel_from_acrylic(cfg, optimum["ca_stat"], optimum["ca_roll"])
    for rpm in RPMS:
        specs[f"auger_{rpm}"] = ("auger", {**base, **steel, "rpm": float(rpm)})
    return specs


def run_all(cfg, root, specs, log=print):
    """Run the validation runs not yet finished; returns {name: exit code}."""
    codes = {}
    for k, (name, (rig, explicit)) in enumerate(specs.items(), 1):
        out = Path(root) / "validation" / name
        if runio.made_with(out, explicit, physics_hash(cfg, explicit["profile"], rig)):
            log(f"[validate] {k}/{len(specs)} {name}: done already")
            codes[name] = 0
            continue
        log(f"[validate] {k}/{len(specs)} {name}: running {rig} ...")
        codes[name] = run_one(cfg, rig, explicit, out, timeout=cfg["runner"]["run_timeout_s"])
        log(f"[validate] {k}/{len(specs)} {name}: {'ok' if codes[name] == 0 else f'FAILED (exit {codes[name]})'}")
    return codes


def summarise(cfg, root, shape, optimum):
    """validation.json content from the finished validation runs."""
    root = Path(root)
    lab, paper = cfg["lab"], cfg["paper_dem"]

    def result(name):
        return runio.read_json(root / "validation" / name / "result.json")

    b, a = result("verify_bucket"), result("verify_anchor")
    verification = {
        "bucket": {"aor_deg": b["aor_deg"], "mse_mm2": b["mse_mm2"], "lab_deg": lab["bucket_aor_deg"],
                   "lab_sd_deg": lab["bucket_aor_sd_deg"], "paper_dem_deg": paper["bucket_aor_deg"],
                   "rel_err_pct": rel_err_pct(b["aor_deg"], lab["bucket_aor_deg"]),
                   "paper_rel_err_pct": paper["bucket_rel_err_pct"], "run_dir": "validation/verify_bucket"},
        "anchor": {"aor_deg": a["aor_deg"], "aor_positions_deg": a["aor_positions_deg"], "mse_deg2": a["mse_deg2"],
                   "lab_deg": lab["anchor_aor_deg"], "lab_sd_deg": lab["anchor_aor_sd_deg"],
                   "paper_dem_deg": paper["anchor_aor_deg"],
                   "rel_err_pct": rel_err_pct(a["aor_deg"], lab["anchor_aor_deg"]),
                   "paper_rel_err_pct": paper["anchor_rel_err_pct"], "run_dir": "validation/verify_anchor"}}
    lab_masses = [f"{m:.6g}" for m in cfg["rigs"]["auger"]["pile_masses_kg"]]
    auger = {}
    for rpm in RPMS:
        r = result(f"auger_{rpm}")
        ours = r["pile_aor_deg"]
        lab_pile = dict(zip(lab_masses, lab["pile_aor_deg"][rpm]))
        auger[rpm] = {
            "rpm": r["rpm"], "mass_flow_kg_s": r["mass_flow_kg_s"], "mass_flow_r2": r["mass_flow_r2"],
            "lab_kg_s": lab["mass_flow_kg_s"][rpm], "lab_sd_kg_s": lab["mass_flow_sd_kg_s"][rpm],
            "paper_dem_kg_s": paper["mass_flow_kg_s"][rpm],
            "rel_err_pct": rel_err_pct(r["mass_flow_kg_s"], lab["mass_flow_kg_s"][rpm]),
            "capacity_estimate_kg_s": r["capacity_estimate_kg_s"], "volumetric_efficiency": r["volumetric_efficiency"],
            "pile_aor_deg": ours, "pile_masses_kg": sorted(float(m) for m in ours),
            "lab_pile_aor_deg": lab_pile, "paper_pile_aor_deg": dict(zip(lab_masses, paper["pile_aor_deg"][rpm])),
            "pile_rel_err_pct": {m: rel_err_pct(ours.get(m), lab_pile[m]) for m in lab_masses},
            "run_dir": f"validation/auger_{rpm}"}
    low, high = auger["250"]["mass_flow_kg_s"], auger["450"]["mass_flow_kg_s"]
    return {"shape": int(shape), "optimum": optimum, "verification": verification, "auger": auger,
            "ratio_450_250": {"ours": high / low if low else None,
                              "lab": lab["mass_flow_kg_s"]["450"] / lab["mass_flow_kg_s"]["250"],
                              "paper_dem": paper["mass_flow_kg_s"]["450"] / paper["mass_flow_kg_s"]["250"]}}
