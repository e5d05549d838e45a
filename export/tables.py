"""`--format csv | json`: every value of the calibrated material with its unit and origin, one row
each (section, name, value, unit, origin), the set's intervals among them."""
import csv
import io
import json

from core.names import FACTORS, PAIRS, SUFFIX, SURFACE_PAIR
from export.material import numerics
from physics.elastic import young

AXES = ("x", "y", "z", "r")
SUFFIX_UNITS = {"_mm": "mm", "_g": "g", "_kg_m3": "kg/m3", "_pct_db": "% dry basis"}   # of [kernel] keys
STATS = ("mean", "min", "max")                                                         # of its T1 triples
UNITS = {"rolling_stiffness_factor": "-", "clump_discretization": "cells per diameter", "gravity_m_s2": "m/s2"}


def pair_origin(code, suffix):
    """Where a pair value comes from (material.py module doc)."""
    if suffix == "rest":
        return f"[pairs.{PAIRS[code]}] restitution"
    if f"{code}_{suffix}" in FACTORS:
        return "the point"
    surface = next(s for s, c in SURFACE_PAIR.items() if c == code)
    return f"ca_{suffix} x [steel_from_acrylic] {surface}_{SUFFIX[suffix]}"


def rows(mat):
    """[{section, name, value, unit, origin}] of every value (material.build's keys)."""
    p, setup = mat["doc"]["params"], mat["doc"]["setup"]
    out = [("source", k, v, "", "") for k, v in mat["source"].items()]
    out += [("point", "shape", mat["shape"], "spheres", "the point")]
    out += [("point", f, mat["point"][f], "-", "the point") for f in FACTORS]
    if mat["set"] is None:
        out.append(("set", "calibrated_set", "none", "", "point.json set = null"))
    else:
        out += [("set", f"{f}_{end}", mat["set"][end][f], "-", "calibrated set interval")
                for f in FACTORS for end in ("lo", "hi")]
    out += [("pairs", f"{code}_{s}", p[f"{code}_{s}"], "-", pair_origin(code, s)) for code in PAIRS for s in SUFFIX]
    for name, m in setup["materials"].items():
        rho, origin = (p["density_kg_m3"], "profile particle density") if name == "corn" else (m["density_kg_m3"], "")
        out += [("materials", f"{name}_density", rho, "kg/m3", origin or f"[materials.{name}]"),
                ("materials", f"{name}_shear_modulus", m["shear_modulus_pa"], "Pa", f"[materials.{name}]"),
                ("materials", f"{name}_poisson", m["poisson"], "-", f"[materials.{name}]"),
                ("materials", f"{name}_young", young(m["shear_modulus_pa"], m["poisson"]), "Pa", "2 G (1 + nu)")]
    for k, sphere in enumerate(mat["template_m"]):
        out += [("kernel", f"sphere{k + 1}_{a}", float(v) * 1e3, "mm", f"[clumps.{mat['shape']}]")
                for a, v in zip(AXES, sphere)]
    for key, v in mat["kernel"].items():
        unit = next(u for s, u in SUFFIX_UNITS.items() if key.endswith(s))
        out += ([("lab kernel", f"{key}.{s}", x, unit, "[kernel] (T1)") for s, x in zip(STATS, v)]
                if isinstance(v, list) else [("lab kernel", key, v, unit, "[kernel]")])
    c = mat["clump"]
    out += [("kernel", "clump_mass", c["mass_kg"], "kg", "sphere union x density"),
            ("kernel", "clump_volume", c["volume_m3"], "m3", "sphere union")]
    out += [("kernel", f"clump_inertia_{k + 1}", v, "kg m2", "principal, about the centre of mass")
            for k, v in enumerate(c["principal_inertia_kg_m2"])]
    out += [("numerics", k, v, UNITS.get(k, ""), "[numerics]") for k, v in numerics(mat).items()]
    out += [("numerics", "dt", mat["dt_s"], "s", "dt_rayleigh_fraction x Rayleigh time of the smallest sphere"),
            ("numerics", "dt_rayleigh_fraction", p["dt_rayleigh_fraction"], "-", "[numerics]"),
            ("numerics", "krot", mat["krot_n_m_per_rad"], "N m/rad", "rolling_stiffness_factor x I_min / dt^2")]
    return [dict(zip(("section", "name", "value", "unit", "origin"), r)) for r in out]


def render_csv(mat):
    """The rows as CSV."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=("section", "name", "value", "unit", "origin"), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows(mat))
    return buf.getvalue()


def render_json(mat):
    """The rows as JSON, with the source and set beside them."""
    return json.dumps({"source": mat["source"], "set": mat["set"], "rows": rows(mat)}, indent=1) + "\n"
