"""Run parameters: the flat key namespace shared by `run-one --set`, yade-batch
table columns and params.json, and the one resolution of a run's input.

Pair keys follow the paper's names: cc = corn-corn, ca = corn-acrylic,
cs = corn-smooth steel, cp = corn-steel plate; suffix _stat = static friction,
_roll = rolling friction, _rest = restitution.

`resolve` gives a run's parameters, `setup` the physics set-up besides them
(materials, numerics, clump templates), `child_input` all a YADE run reads (its
params.json: those, and the lab data its measurement compares with);
`physics_hash` hashes only what changes a simulation: parameter and set-up values,
not `source` texts, lab or report-only values (restitution_measured), nor where
the run lives; `material_hash` the material a study simulates (the grain, its
contacts and numerics), which a run kept in the repository records.
"""
import hashlib
import json

from typing import Any, Mapping

from core.config import Config, check_rig, data_path, rig_values, scale_notes
from core.lab import bucket_reference
from core.names import BED_SHAPE, DEFAULT_ROLLING, DEFAULT_WALL_SPIN, FILL_RIGS, PAIRS, PROFILE_RIGS, PROFILES, \
    SCALED_RIGS, SUFFIX
from core.schema import FRACTION, POS, RIGS, YADE_SEED_MAX, ConfigError, Num, Str

RIG_NAMES = tuple(RIGS)
NOT_COMPARED = ("out",)  # run location, not physics: ignored when a run is matched to its table row
FILL = {                 # bucket and anchor: make a fill and stop (save_fill = 1), or start from a saved one
    "save_fill": Num(0, 1, integer=True),
    "fill_file": Str(),  # fill.npz of a save_fill run; "" = pour a fill of its own
}
PAIR_KEYS = tuple(f"{p}_{s}" for p in PAIRS for s in SUFFIX)

COMMON = {
    "shape": Num(1, None, integer=True),
    "seed": Num(0, YADE_SEED_MAX, integer=True),
    "profile": Str(PROFILES),
    "density_kg_m3": POS,
    "dt_rayleigh_fraction": Num(0.01, 0.5),
    **{k: (Num(0.0, 1.0, lo_open=True) if k.endswith("_rest") else FRACTION) for k in PAIR_KEYS},
}
PHYSICS_MATERIAL = ("density_kg_m3", "shear_modulus_pa", "poisson")
PHYSICS_NUMERICS = ("rolling_stiffness_factor", "clump_discretization", "gravity_m_s2")
MATERIAL_TABLES = ("kernel", "materials", "clumps", "numerics", "pairs")   # the material_hash


def spec(rig: str) -> dict[str, Any]:
    """{key: checker} of every parameter the rig accepts."""
    if rig not in RIGS:
        raise ConfigError("rig", rig, f"one of {list(RIG_NAMES)}")
    return {**COMMON, **{k: v for k, v in RIGS[rig].fields.items() if k != "source"},
            **(FILL if rig in FILL_RIGS else {})}


def defaults(cfg: Config, rig: str, profile: str) -> dict[str, Any]:
    """Every parameter of `rig` at its config value for `profile`."""
    d = {"shape": 2, "seed": 1, "profile": profile,
         "density_kg_m3": cfg["materials"]["corn"]["density_kg_m3"],
         "dt_rayleigh_fraction": cfg["numerics"]["dt_rayleigh_fraction"]}
    for p, pair in PAIRS.items():
        for s, field in SUFFIX.items():
            d[f"{p}_{s}"] = cfg["pairs"][pair][field]
    d.update(rig_values(cfg, rig, profile) if rig in PROFILE_RIGS
             else {k: v for k, v in cfg["rigs"][rig].items() if k != "source"})
    if rig in FILL_RIGS:
        d.update(save_fill=0, fill_file="")
    return d


def after_fill(key: str) -> bool:
    """Parameters a saved fill may differ in from the run that loads it: the pair properties
    (friction is applied after filling) and the fill keys themselves."""
    return key in PAIR_KEYS or key in FILL


def fill_mismatch(made_with: Mapping[str, Any], params: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    """[(key, fill's value, run's value)] of the parameters that define a fill and differ."""
    return [(k, made_with.get(k), v) for k, v in params.items() if not after_fill(k) and made_with.get(k) != v]


def parse_value(text: str) -> Any:
    """'3' -> 3, '0.2' -> 0.2, '[1, 2]' -> [1.0, 2.0], anything else stays a string."""
    text = text.strip()
    if text.startswith("[") and text.endswith("]"):
        return [parse_value(t) for t in text[1:-1].split(",") if t.strip()]
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def resolve(cfg: Config, rig: str, explicit: Mapping[str, Any]) -> dict[str, Any]:
    """Defaults for the profile, then `explicit` on top; every value checked."""
    checkers = spec(rig)
    for k in explicit:
        if k not in checkers and k not in NOT_COMPARED:
            raise ConfigError(k, explicit[k], f"a parameter of rig '{rig}': {', '.join(sorted(checkers))}")
    profile = explicit.get("profile", "quick")
    checkers["profile"]("profile", profile)
    params = defaults(cfg, rig, profile)
    for k, v in explicit.items():
        if k in NOT_COMPARED:
            continue
        if isinstance(checkers[k], Num) and not checkers[k].integer and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        checkers[k](k, v)
        params[k] = v
    if rig == "auger" and params["keep_pile"] != "stream":
        params.pop("record_s")      # unused: left out so that runs made before the keys existed stay current
        params.pop("record_drop_mm")
    elif rig == "auger" and not params["record_drop_mm"] < params["plate_drop_mm"]:
        raise ConfigError("record_drop_mm", params["record_drop_mm"],
                          f"> 0 and < plate_drop_mm = {params['plate_drop_mm']!r} (the stream is recorded above the plate)")
    if rig == "pile" and not params["stream_file"]:
        raise ConfigError("stream_file", "", "the stream.npz of an auger run with keep_pile=stream (--set stream_file=...)")
    if str(params["shape"]) not in cfg["clumps"]:
        raise ConfigError("shape", params["shape"], f"one of the clump templates {sorted(int(k) for k in cfg['clumps'])}")
    if rig == "roll" and len(cfg["clumps"][str(params["shape"])]["spheres_mm"]) > 2:
        raise ConfigError("shape", params["shape"], "a 1- or 2-sphere template (the rolling prediction needs a kernel resting on 1 or 2 spheres)")
    if rig in SCALED_RIGS:
        check_rig(cfg, "", params)
    return params


def setup(cfg: Config, rig: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """The physics set-up a run of `rig` with resolved `params` needs besides them: materials,
    numerics and the clump templates it uses (sphere centres and radii [mm])."""
    shapes = {str(params["shape"])} | ({str(BED_SHAPE)} if rig == "drop" else set())
    numerics = {k: cfg["numerics"][k] for k in PHYSICS_NUMERICS}
    for key, default in (("rolling_model", DEFAULT_ROLLING), ("wall_spin", DEFAULT_WALL_SPIN)):
        if cfg["numerics"][key] != default:
            numerics[key] = cfg["numerics"][key]
    out: dict[str, Any] = {"materials": {n: {k: m[k] for k in PHYSICS_MATERIAL} for n, m in cfg["materials"].items()},
           "numerics": numerics,
           "clumps_mm": {s: cfg["clumps"][s]["spheres_mm"] for s in sorted(shapes)}}
    if params.get("screw_stl"):
        out["screw_stl_path"] = str(data_path(cfg, params["screw_stl"]))
    return out


def short_hash(obj: Any) -> str:
    """12 hex digits of the sha256 of `obj` as canonical JSON (sorted keys): the project's one digest of values."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:12]


def physics_hash(params: Mapping[str, Any], physics: Mapping[str, Any]) -> str:
    """Hash of what changes a simulation: the resolved `params` and the `physics` set-up (values only)."""
    return short_hash({"params": params, "setup": physics})


def material_hash(cfg: Mapping[str, Any]) -> str:
    """short_hash of the material a study simulates: its MATERIAL_TABLES without the `source` texts.
    A run kept in the repository counts for a study only with the study's material hash (core.reference)."""
    def values(x: Any) -> Any:
        return {k: values(v) for k, v in x.items() if k != "source"} if isinstance(x, dict) else x
    return short_hash({table: values(cfg[table]) for table in MATERIAL_TABLES})


def lab_context(cfg: Config, rig: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """What a run's own measurement compares with (not physics: left out of the physics hash)."""
    lab = cfg["lab"]
    if rig == "bucket":
        return {"bucket_reference_h_mm": bucket_reference(cfg, params["length_mm"], params["cell_mm"]).tolist()}
    if rig == "anchor":
        return {"anchor_aor_deg": lab["anchor_aor_deg"]}
    if rig == "auger":
        return {"bulk_density_kg_m3": cfg["kernel"]["bulk_density_kg_m3"][0]}
    return {}


def wall_limit(cfg: Config, rig: str) -> float | None:
    """A run's wall-time limit [s]: runner.run_timeout_s, but none for a pile run (yade_scripts/pile.py), whose
    pour is bounded by its time_cap_s and whose progress is kept in hourly checkpoints: a 40 kg pour takes days,
    and only a stalled heartbeat (runner.stall_timeout_s) ends it early."""
    return None if rig == "pile" else cfg["runner"]["run_timeout_s"]


def child_input(cfg: Config, rig: str, explicit: Mapping[str, Any], run_id: str,
                script: str | None = None) -> dict[str, Any]:
    """params.json content of run `run_id` of `rig` (run by yade_scripts/<script>.py, default the
    rig's own; without its token): raises ConfigError naming the bad key before anything is written."""
    params = resolve(cfg, rig, explicit)
    physics = setup(cfg, rig, params)
    return {"rig": rig, "script": script or rig, "run_id": run_id, "params": params,
            "explicit": {k: v for k, v in explicit.items() if k not in NOT_COMPARED},
            "setup": physics, "lab": lab_context(cfg, rig, params), "timeout_s": wall_limit(cfg, rig),
            "scale": scale_notes(cfg, rig, params["profile"]) if rig in SCALED_RIGS else {},
            "config_hash": cfg["_hash"], "physics_hash": physics_hash(params, physics)}


def mass_flow_only(cfg: Config) -> dict[str, Any]:
    """Explicit parameters of an auger run for the mass flow alone: no pile kept, and the rig's own
    pile masses (unused then), so that its physics hash does not follow a profile's pile."""
    return {"keep_pile": "no", "pile_masses_kg": cfg["rigs"]["auger"]["pile_masses_kg"]}


def steel_from_acrylic(cfg: Config, ca_stat: float, ca_roll: float) -> dict[str, float]:
    """cs_/cp_ friction of the auger pairs derived from a calibrated corn-acrylic set (T2 notes a, b)."""
    f = cfg["steel_from_acrylic"]
    return {"cs_stat": min(1.0, ca_stat * f["smooth_steel_static"]), "cs_roll": min(1.0, ca_roll * f["smooth_steel_rolling"]),
            "cp_stat": min(1.0, ca_stat * f["steel_plate_static"]), "cp_roll": min(1.0, ca_roll * f["steel_plate_rolling"])}
