"""`./study auger-assumptions`: the auger rig's assumptions measured one at a time (issue:
validation that validates), at Table 2 on the profile's auger, each at every validation speed.

Each variant changes one thing from the config (`baseline`); the runs go under
results/<profile>/auger_assumptions/<variant>_<rpm>/ through the same launcher as the
validation; `baseline` is the config itself (the validation's auger, mass flow only). The fit window is a
post-processing choice, measured on every run's 4 Hz series at once (measure.massflow.refits)
beside the run's own fit.
"""
from typing import Any, Collection, Mapping

from core.config import Config, rig_values
from core.schema import ConfigError
from core.params import child_input, mass_flow_only
from measure import massflow
from postproc.validation import speeds


def variants(cfg: Config) -> dict[str, tuple[str, dict[str, float]]]:
    """{name: (what changes and why, explicit parameters)} from the config's auger."""
    rig, ca = cfg["rigs"]["auger"], cfg["pairs"]["corn-acrylic"]
    ratio = cfg["steel_from_acrylic"]["steel_plate_static"]           # the paper's 1.58 (§Validation; T2 note b)
    roll = min(1.0, ca["rolling"] * ratio)
    steel = {"cs_stat": min(1.0, ca["static"] * ratio), "cs_roll": roll,
             "cp_roll": roll}     # the plate is never reached without a pile; one wall mu_r keeps rolling native
    gap = (rig["tube_inner_diameter_mm"] - rig["flight_diameter_mm"]) / 2
    return {
        "baseline": (f"the config: hopper {rig['hopper_height_mm']:g} mm, corn-steel = corn-acrylic (T2 note a), "
                     f"feed {rig['feed_rate_kg_s']:g} kg/s, clearance {gap:g} mm as drawn", {}),
        "hopper_100": ("hopper head 100 mm above the axis (half the baseline's)", {"hopper_height_mm": 100.0}),
        "steel_x1.58": ("corn-steel friction 1.58 x corn-acrylic (the paper's text, §Validation)",
                        steel),
        "clearance_2mm": ("tube-flight clearance 2 mm instead of as drawn",
                          {"flight_diameter_mm": rig["tube_inner_diameter_mm"] - 4.0}),
        "feed_5": ("feed offered 5 kg/s instead of the lab's 20", {"feed_rate_kg_s": 5.0}),
    }


def docs(cfg: Config, profile: str, shape: int = 2, only: Collection[str] | None = None,
         rpms: Collection[str] | None = None) -> dict[str, dict[str, Any]]:
    """{run name: child_input doc} of every variant (or those named in `only`) at every validation
    speed (or those in `rpms`, as text like "250"), mass flow only. An unknown name or speed is a
    ConfigError naming the allowed ones."""
    known, lab_speeds = variants(cfg), speeds(cfg)
    for key, asked, allowed in (("--only", only, list(known)), ("--rpm", rpms, lab_speeds)):
        bad = sorted(set(asked or ()) - set(allowed))
        if bad:
            raise ConfigError(key, bad[0], f"one of {allowed}")
    out = {}
    for name, (_, explicit) in known.items():
        if only and name not in only:
            continue
        for rpm in (r for r in lab_speeds if not rpms or r in rpms):
            run = f"{name}_{rpm}"
            out[run] = child_input(cfg, "auger", {"profile": profile, "shape": int(shape), "rpm": float(rpm),
                                                  **mass_flow_only(cfg), **explicit}, run)
    return out


def table(cfg: Config, profile: str, results: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows (variant, what, rpm, mass flow [kg/s], R2, fit, massflow.refits [kg/s], lab [kg/s], rel. error
    [%], CPU [h]) from {run name: result.json}."""
    lab, rows, tol = cfg["lab"]["mass_flow_kg_s"], [], rig_values(cfg, "auger", profile)["steady_tol"]
    for name, (what, _) in variants(cfg).items():
        for rpm in speeds(cfg):
            r = results.get(f"{name}_{rpm}")
            if r is not None:
                flow = r["mass_flow_kg_s"]
                rows.append({"variant": name, "what": what, "rpm": rpm, "mass_flow_kg_s": flow,
                             "r2": r["mass_flow_r2"], "fit": r["fit_method"], **massflow.refits(r["mass_series"], tol),
                             "lab_kg_s": lab[rpm], "rel_err_pct": 100 * (flow - lab[rpm]) / lab[rpm],
                             "cpu_h": r["cpu_s"] / 3600})
    return rows
