"""The full-size auger across the calibrated set (doe.validate_set's runs) -> validation_set.json:
per speed the mass flow at each point, the band over the set's points (Table 2 apart: the paper's
point, not ours), the lab and the paper's EDEM beside it, and whether the lab lies inside the band.

validation_set.json: shape, points {tag: {factor: value}}, rule, speeds {rpm: {flows_kg_s {tag: kg/s},
table2_kg_s, band {min, max, mean, sd (ddof 1), n} over the set's points, lab_kg_s, lab_sd_kg_s,
paper_dem_kg_s, lab_inside (min <= lab <= max), lab_distance_kg_s (0 inside, else to the nearer
edge), liggghts (the committed twins at Table 2, postproc.validation.committed_twins, or None)}},
cpu_s (the runs' own), versions.
"""
from pathlib import Path

import numpy as np

from core import names, result_schema
from core.versions import versions
from postproc.validation import committed_twins, speeds

TABLE2 = "table2"
TWIN_PROFILE = "quick"   # the LIGGGHTS twins of ./study crosscheck run the full-size auger of the quick profile


def run_name(tag, rpm):
    """The run folder of point `tag` at `rpm` [rpm, as text]."""
    return f"auger_{tag}_{rpm}"


def band(values):
    """{min, max, mean, sd (ddof 1, None for one), n} of mass flows [kg/s]."""
    v = np.asarray(values, float)
    return {"min": float(v.min()), "max": float(v.max()), "mean": float(v.mean()),
            "sd": float(v.std(ddof=1)) if len(v) > 1 else None, "n": int(len(v))}


def summarise(cfg, base, shape, points, rule):
    """validation_set.json (module doc) from the finished runs auger_<tag>_<rpm> under `base`."""
    lab, paper = cfg["lab"], cfg["paper_dem"]
    out, cpu = {}, 0.0
    for rpm in speeds(cfg):
        flows = {}
        for tag in points:
            r = result_schema.load("auger", Path(base) / run_name(tag, rpm) / names.RESULT)
            flows[tag], cpu = r["mass_flow_kg_s"], cpu + r["cpu_s"]
        ours = [v for t, v in flows.items() if t != TABLE2]
        b = band(ours) if ours else None
        target = lab["mass_flow_kg_s"][rpm]
        inside = b is not None and b["min"] <= target <= b["max"]
        out[rpm] = {"flows_kg_s": flows, "table2_kg_s": flows.get(TABLE2), "band": b, "lab_kg_s": target,
                    "lab_sd_kg_s": lab["mass_flow_sd_kg_s"][rpm], "paper_dem_kg_s": paper["mass_flow_kg_s"][rpm],
                    "lab_inside": inside,
                    "lab_distance_kg_s": None if b is None else 0.0 if inside else
                    float(min(abs(target - b["min"]), abs(target - b["max"]))),
                    "liggghts": committed_twins(cfg, TWIN_PROFILE, shape, rpm)}
    return {"shape": int(shape), "points": points, "rule": rule, "speeds": out, "cpu_s": cpu, "versions": versions()}


def sentence(doc):
    """One sentence per speed: the band, the lab, inside or how far."""
    parts = []
    for rpm, s in doc["speeds"].items():
        b = s["band"]
        if b is None:
            parts.append(f"{rpm} rpm: Table 2 only, {s['table2_kg_s']:.3f} kg/s (lab {s['lab_kg_s']})")
            continue
        where = ("inside our band" if s["lab_inside"] else
                 f"{s['lab_distance_kg_s']:.3f} kg/s outside our band")
        parts.append(f"{rpm} rpm: {b['min']:.3f}-{b['max']:.3f} kg/s over {b['n']} points of the set (mean "
                     f"{b['mean']:.3f}), lab {s['lab_kg_s']} +- {s['lab_sd_kg_s']} {where}, EDEM {s['paper_dem_kg_s']}")
    return "; ".join(parts) + "."
