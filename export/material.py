"""The calibrated material of a profile, as every export format reads it.

Its point is the one `./study validate` ran at (results/<profile>/validation/point.json: shape,
point, rule, set, config_hash). Around it, as the validation's auger runs resolve them
(doe.validate.run_specs, core.params.child_input): the [pairs] restitution, the corn-steel pairs
from the corn-acrylic ones ([steel_from_acrylic], core.params.steel_from_acrylic), [materials],
[numerics], the [clumps.<shape>] template and the particle density of the profile
(doe.density.profile_density). Values in SI units unless a key says otherwise.
"""
import json

import numpy as np

from core import names, versions
from core.params import COMMON, child_input
from core.schema import ConfigError, Num, Str
from doe.validate import run_specs
from physics import clumps, elastic


def read_point(cfg, path):
    """The checked point.json at `path`: ConfigError naming the file or the bad field and its range."""
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError("point", str(path), "an existing file: run ./study validate first") from None
    except json.JSONDecodeError as e:
        raise ConfigError(str(path), "<file>", f"valid JSON ({e})") from None
    if not isinstance(doc, dict):
        raise ConfigError(str(path), type(doc).__name__, "a JSON object with shape, point, rule, set, config_hash")
    shapes = sorted(int(s) for s in cfg["clumps"])
    Num(integer=True)("shape", doc.get("shape"))
    if doc["shape"] not in shapes:
        raise ConfigError("shape", doc["shape"], f"one of the clump templates {shapes}")
    for key in ("rule", "config_hash"):
        Str()(key, doc.get(key))
    check_factors("point", doc.get("point"), cfg)
    if doc.get("set") is not None:
        for end in ("lo", "hi"):
            check_factors(f"set.{end}", (doc["set"] if isinstance(doc["set"], dict) else {}).get(end), cfg)
        for f in names.FACTORS:
            if doc["set"]["lo"][f] > doc["set"]["hi"][f]:
                raise ConfigError(f"set.lo.{f}", doc["set"]["lo"][f], f"<= set.hi.{f} ({doc['set']['hi'][f]})")
    return doc


def check_factors(key, values, cfg):
    """ConfigError unless `values` is {factor: number in its [doe] bounds} for every design factor."""
    if not isinstance(values, dict):
        raise ConfigError(key, values, f"an object with {', '.join(names.FACTORS)}")
    for f in names.FACTORS:
        checker = Num(*cfg["doe"]["bounds"][f])
        try:
            checker(f"{key}.{f}", values.get(f))
        except ConfigError as e:
            raise ConfigError(e.key, "missing" if f not in values else e.value,
                              f"{checker.describe()} ([doe] bounds.{f})") from None


def build(study, point):
    """The material of the study's profile (core.study.Study) at the checked `point` (read_point):
    {source, shape, point, set, doc (the run document: params, setup), kernel (the lab's [kernel], T1),
    template_m, clump, dt_s, krot_n_m_per_rad}."""
    cfg, profile = study.config, study.profile
    specs = run_specs(study, point["point"], point["shape"], cfg["doe"]["seed"])
    rig, explicit = next(spec for spec in specs.values() if spec[0] == "auger")
    run = child_input(cfg, rig, explicit, "export")
    doc = {"rig": "export", "run_token": "export", "params": {k: v for k, v in run["params"].items() if k in COMMON},
           "setup": run["setup"], "lab": {}, "scale": {}, "timeout_s": run["timeout_s"]}
    p, corn = doc["params"], doc["setup"]["materials"]["corn"]
    template = np.asarray(doc["setup"]["clumps_mm"][str(point["shape"])], float) * 1e-3
    mp = clumps.mass_properties(template, p["density_kg_m3"], cell=template[:, 3].min() / 25)
    dt = p["dt_rayleigh_fraction"] * elastic.rayleigh_time(template[:, 3].min(), p["density_kg_m3"],
                                                           corn["shear_modulus_pa"], corn["poisson"])
    krot = elastic.rolling_stiffness(doc["setup"]["numerics"]["rolling_stiffness_factor"],
                                     mp["principal_inertia_kg_m2"][0], dt)
    source = {"profile": profile, "config_hash": cfg["_hash"], "point_config_hash": point["config_hash"],
              "project": versions.git_commit(), "rule": point["rule"]}
    return {"source": source, "shape": point["shape"], "point": point["point"], "set": point["set"], "doc": doc,
            "kernel": {k: v for k, v in cfg["kernel"].items() if k != "source"},
            "template_m": template, "dt_s": dt, "krot_n_m_per_rad": krot,
            "clump": {"mass_kg": mp["mass_kg"], "volume_m3": mp["volume_m3"],
                      "principal_inertia_kg_m2": mp["principal_inertia_kg_m2"].tolist()}}


def numerics(mat):
    """[numerics] of the material with the two keys a run's set-up leaves out at their defaults."""
    return {"rolling_model": names.DEFAULT_ROLLING, "wall_spin": names.DEFAULT_WALL_SPIN,
            **mat["doc"]["setup"]["numerics"]}


def source_lines(mat, comment="#"):
    """The source of an export, one `comment`-prefixed line per item."""
    s, fixed = mat["source"], mat["set"]
    rows = [f"profile {s['profile']}, config hash {s['config_hash']} (point chosen with {s['point_config_hash']}), "
            f"project {s['project']}",
            f"point ({mat['shape']}-sphere kernel): " + ", ".join(f"{f} {mat['point'][f]:.6g}" for f in names.FACTORS),
            f"rule: {s['rule']}",
            "calibrated set: " + ("none" if fixed is None else ", ".join(
                f"{f} [{fixed['lo'][f]:.6g}, {fixed['hi'][f]:.6g}]" for f in names.FACTORS))]
    return "\n".join(f"{comment} {r}" for r in rows)
