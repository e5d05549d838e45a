"""What each result.json must hold, checked before a result is counted.

One schema per result: the seven rigs, "fill" (a bucket or anchor run with save_fill = 1)
and "density" (yade_scripts/density.py: the bucket's loose fill only); each is a dict
{key: kind} plus the keys scene.Run.finish adds to every result (RUN). Kinds: NUM (a
finite number; bool is not one), INT, STR, BOOL, DICT (any object), LIST(kind),
MAP(kind) (an object with values of kind), OPTIONAL(kind) (kind or null), RECORD({...}).
A key may be null only where the schema says OPTIONAL. Keys a schema does not name are
allowed; NaN or infinity is not, anywhere. Physical ranges: ANGLE (an angle of repose in
[0, 90] deg), NONNEG (MSEs, masses, heights >= 0), SIDES (one value per anchor side, 4); and
RULES across keys: a bucket angle only with kernels discharged, an anchor result with at least
one side measured. An anchor side whose fit fell back to the default angle 0 (method 'flat':
fewer than 2 cells of grain, postproc.angles.slope_angle) is not an angle: measured_sides() leaves
it out. Standard library only (the bottom layer).
"""
import json
import math
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

_MISSING = object()


class BadResult(ValueError):
    """A result.json that does not hold what its rig writes; names the file and the key."""

    def __init__(self, path: str | Path, key: str | None, why: str) -> None:
        self.path, self.key, self.why = path, key, why
        super().__init__(f"{path}: {why}" if key is None else f"{path}: {key} {why}")


class Kind:
    """What a value must be: `need` (noun phrase), test(value), and parts(value, where) ->
    (where, kind, value) of the values inside it, checked in turn."""

    def __init__(self, need: str, test: Callable[[Any], bool], parts: "Parts" = lambda value, where: ()) -> None:
        self.need, self.test, self.parts = need, test, parts

    def problem(self, value: Any, where: str) -> tuple[str, str] | None:
        """(where, why) of the first fault in `value` at `where`, else None."""
        if value is _MISSING:
            return where, f"missing ({self.need} required)"
        if not self.test(value):
            text = repr(value)
            return where, f"= {text if len(text) <= 60 else text[:57] + '...'}: {self.need} required"
        for at, kind, item in self.parts(value, where):
            found = kind.problem(item, at)
            if found:
                return found
        return None


Parts = Callable[[Any, str], Iterable[tuple[str, Kind, Any]]]    # parts(value, where) of a Kind


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _inside(kind_of: Callable[[Any], Kind]) -> Parts:
    """parts() of a list or an object: each item with kind_of(key)."""
    def parts(value: Any, where: str) -> Iterator[tuple[str, Kind, Any]]:
        items = value.items() if isinstance(value, dict) else enumerate(value)
        return ((f"{where}[{k!r}]", kind_of(k), v) for k, v in items)
    return parts


ANY: Kind = Kind("a finite number", lambda v: not isinstance(v, float) or math.isfinite(v),
           lambda v, where: _inside(lambda k: ANY)(v, where) if isinstance(v, (dict, list)) else ())
NUM = Kind("a finite number", _number)
INT = Kind("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool))
STR = Kind("a string", lambda v: isinstance(v, str))
BOOL = Kind("true or false", lambda v: isinstance(v, bool))
DICT = Kind("an object", lambda v: isinstance(v, dict), ANY.parts)
ANGLE = Kind("an angle in [0, 90] deg", lambda v: _number(v) and 0.0 <= v <= 90.0)
NONNEG = Kind("a finite number >= 0", lambda v: _number(v) and v >= 0.0)
N_SIDES = 4                   # anchor sides (postproc.angles.SIDES; [lab] anchor_positions)
FALLBACK = "flat"             # the method of a side fit that fell back to the default angle 0


def LIST(kind: Kind) -> Kind:
    return Kind("a list", lambda v: isinstance(v, list), _inside(lambda k: kind))


def MAP(kind: Kind) -> Kind:
    return Kind("an object", lambda v: isinstance(v, dict), _inside(lambda k: kind))


def SIDES(kind: Kind) -> Kind:
    return Kind(f"a list of {N_SIDES} items (one per anchor side)", lambda v: isinstance(v, list) and len(v) == N_SIDES,
                _inside(lambda k: kind))


def OPTIONAL(kind: Kind) -> Kind:
    return Kind(f"{kind.need} or null", lambda v: v is None or kind.test(v),
                lambda v, where: () if v is None else kind.parts(v, where))


def RECORD(schema: Mapping[str, Kind]) -> Kind:
    """An object with every key of `schema` {key: kind}; other keys are checked by ANY."""
    def parts(value: Any, where: str) -> tuple[tuple[str, Kind, Any], ...]:
        at: Callable[[str], str] = (lambda k: f"{where}.{k}") if where else (lambda k: str(k))
        named = ((at(k), kind, value.get(k, _MISSING)) for k, kind in schema.items())
        return (*named, *((at(k), ANY, v) for k, v in value.items() if k not in schema))
    return Kind("an object", lambda v: isinstance(v, dict), parts)


NUMLIST = LIST(NUM)
RUN = {"sim_time_s": NUM, "steps": INT, "cpu_s": NUM, "wall_s": NUM, "scale": DICT, "profile": STR, "shape": INT,
       "derived": DICT, "versions": DICT, "run_token": STR}                     # scene.Run.finish
FILL = {"fill_mass_kg": NONNEG, "fill_height_mm": NONNEG, "fill_bulk_density_kg_m3": NONNEG, "fill_stopped_by": STR,
        "fill_sim_time_s": NUM, "n_clumps_filled": INT}                         # bucket/anchor loose fill
_RIGS = {
    "drop": {"target": STR, "pair": STR, "restitution": NUM, "restitution_velocity": NUM,
             "restitution_expected": NUM, "relative_error": NUM, "drop_height_mm": NUM, "rebound_height_mm": NUM,
             "impact_speed_m_s": NUM},
    "roll": {"target": STR, "mu_r": NUM, "launch_speed_m_s": NUM, "distance_mm": NUM,
             "distance_predicted_mm": OPTIONAL(NUM), "distance_ratio": OPTIONAL(NUM), "stopped": BOOL,
             "decel_m_s2": NUM, "decel_predicted_m_s2": NUM, "decel_ratio": OPTIONAL(NUM), "max_slip_m_s": NUM,
             "stop_time_s": NUM, "ang_decel_rad_s2": NUM, "ang_decel_predicted_rad_s2": NUM, "rolling_model": STR,
             "levers_mm": NUMLIST, "contact_loads_n": NUMLIST, "com_to_line_mm": NUM},   # None: mu_r = 0, never stops
    "slide": {"target": STR, "incline_deg": NUM, "mu_s": NUM, "friction_angle_deg": NUM, "displacement_mm": NUM,
              "slid": BOOL, "accel_m_s2": NUM, "accel_predicted_m_s2": NUM, "spin_rad_s": NUM},
    "bucket": {"aor_deg": ANGLE, "aor_fit_r2": NUM, "aor_fit_method": STR, "aor_plateau_cells": INT,
               "flank_cells": INT, "flank_len_kernels": NUM, "flank_too_short": BOOL, "flank_reason": OPTIONAL(STR),
               "mse_mm2": NONNEG, "profile_x_mm": NUMLIST, "profile_h_mm": LIST(NONNEG), "profile_lab_mm": NUMLIST,
               "n_clumps": INT, "mass_in_box_kg": NONNEG, "mass_discharged_kg": NONNEG, "discharge_stopped_by": STR,
               "discharge_sim_time_s": NUM, "discharge_series": LIST(NUMLIST), **FILL},
    "anchor": {"aor_deg": ANGLE, "aor_positions_deg": SIDES(ANGLE), "aor_fit_methods": SIDES(STR), "mse_deg2": NONNEG,
               "saturated": BOOL, "saturation_reason": OPTIONAL(STR), "apex_height_mm": NUM, "available_mm": NUM,
               "flank_len_kernels": NUM,
               "heap_mass_kg": NONNEG, "n_clumps": INT, "lift_sim_time_s": NUM, "lift_ended_by": STR,
               "heap_free_s": OPTIONAL(NUM), "heap_stopped_by": STR, **FILL},
    "auger": {"rpm": NUM, "mass_flow_kg_s": NUM, "mass_flow_r2": NUM, "fit_window_s": NUMLIST, "fit_method": STR,
              "steady": BOOL, "steady_rule": STR, "t_end_s": NUM,
              "mass_series": LIST(NUMLIST), "mass_discharged_kg": NONNEG, "pile_aor_deg": MAP(OPTIONAL(ANGLE)),
              "piles": MAP(RECORD({"t_s": NUM, "aor_deg": OPTIONAL(ANGLE), "n_kernels": INT, "file": OPTIONAL(STR)})),
              "pile_snapshots": MAP(STR), "pile_masses_not_reached_kg": NUMLIST, "n_clumps_max": INT,
              "capacity_estimate_kg_s": NUM, "capacity_bulk_density_kg_m3": NUM,
              "volumetric_efficiency": OPTIONAL(NUM), "swept_volume_per_turn_m3": NUM, "facets": MAP(INT)},
    "pile": {"mass_flow_kg_s": NUM, "mass_flow_r2": NUM, "fit_window_s": NUMLIST, "fit_method": STR,
             "stream_flow_kg_s": NUM, "flow_ratio": NUM, "auger_flow_kg_s": NUM, "mass_series": LIST(NUMLIST),
             "inserted_series": LIST(NUMLIST), "pile_aor_deg": MAP(NUM),
             "piles": MAP(RECORD({"t_s": NUM, "aor_deg": NUM, "angles_deg": NUMLIST, "heap": BOOL,
                                  "ring_aor_deg": NUM, "n_kernels": INT, "mass_kg": NUM, "file": STR,
                                  "checkpoint": STR})),
             "pile_masses_not_reached_kg": NUMLIST, "measured": STR, "replay_rule": STR, "passes": INT,
             "kernels_waited": INT, "kernels_dropped": INT, "inserted_kg": NUM, "on_plate_kg": NUM, "lost_kg": NUM,
             "pour_time_s": NUM, "n_clumps": INT, "n_frozen_max": INT, "resumed_from_s": OPTIONAL(NUM),
             "cpu_s_total": NUM, "stream_fingerprint": STR},      # time_split, time_split_total_s: since 2026-12-21, not in older kept runs
    "fill": {**FILL, "fill_file": STR},
    "density": {**FILL, "particle_density_kg_m3": NUM},
}
def measured_sides(result: Mapping[str, Any]) -> list[tuple[int, float]]:
    """[(side number 1..4, angle [deg])] of an anchor result's sides that did not fall back (FALLBACK)."""
    return [(k, a) for k, (a, m) in enumerate(zip(result["aor_positions_deg"], result["aor_fit_methods"]), 1)
            if m != FALLBACK]


def _discharged(r: Mapping[str, Any]) -> tuple[str, str] | None:
    if r["mass_discharged_kg"] <= 0.0:
        return "aor_deg", f"= {r['aor_deg']!r}: an angle only with kernels discharged (mass_discharged_kg = 0)"
    return None


def _some_side(r: Mapping[str, Any]) -> tuple[str, str] | None:
    if not measured_sides(r):
        return "aor_fit_methods", f"= {r['aor_fit_methods']!r}: at least one side measured (every side fell back " \
                                  "to the default angle 0: no heap)"
    return None


RULES = {"bucket": _discharged, "anchor": _some_side}       # (key, why) of a result that breaks the rule, else None
FINISHED: dict[str, Any] = {}                               # schema "any": what finish() adds, RUN alone
SCHEMAS = {name: RECORD({**keys, **RUN}) for name, keys in {**_RIGS, "any": FINISHED}.items()}


def check(rig: str, result: dict[str, Any], path: str | Path) -> dict[str, Any]:
    """`result` (a parsed result.json of schema `rig`, a key of SCHEMAS) if it is sound, else
    BadResult naming `path` and the first bad key."""
    if not isinstance(result, dict):
        raise BadResult(path, None, f"a JSON object required, not {type(result).__name__}")
    found = SCHEMAS[rig].problem(result, "") or (RULES[rig](result) if rig in RULES else None)
    if found:
        raise BadResult(path, *found)
    return result


def load(rig: str, path: str | Path) -> dict[str, Any]:
    """check() the JSON file `path` (an unreadable or invalid file is a BadResult; OSError when missing)."""
    try:
        result = json.loads(Path(path).read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BadResult(path, None, f"not valid JSON ({e})") from None
    return check(rig, result, path)
