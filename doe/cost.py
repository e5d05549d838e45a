"""Cost estimate of a design before it runs [core-hours].

cost = sphere-seconds simulated / dt / throughput, with
  spheres = kernels poured (yade_scripts.fill.kernel_count) x spheres per kernel,
  dt = dt_rayleigh_fraction x Rayleigh time of the smallest sphere,
  sphere-seconds: pour + settle (0.3 s) with all spheres (once per test and shape with a
    shared fill, doe.fill = "shared", and then 0.02 s of settling again per run), then
    bucket: 0.5 s of outflow with all of them and the rest of the discharge (2.5 s in all at
            100 mm fill height, scaled with sqrt(height)) with the 35 % left in the box,
    anchor: the lift ((fill + clearance) / speed) with all spheres, 0.5 s settling of the heap,
  throughput = YADE sphere-steps per second per core (`rate`: throughput(results/bench/bench.json)).
The constants are what the quick runs showed; `./study collect` reports the measured cost.
"""
import json
import math

from pathlib import Path
from typing import Any, Mapping, Sequence

from core import reference
from core.config import Config, replicates, rig_values
from core.jsonio import read_json
from core.names import PARAMS, RESULT, TESTS
from core.layout import reference_dir
from physics import clumps, elastic
from physics.fill import kernel_count

DEFAULT_THROUGHPUT = 6e5          # sphere-steps / s / core of a small (quick-scale) bed on a 2-core machine;
                                  # a paper-scale bed runs ~3x slower (README, Performance): run ./study bench
FILL_S = 0.3
RESETTLE_S = 0.02                 # a run from a shared fill settles it again under its own friction (fill-bias runs)
OUTFLOW_S = 0.5
RETAINED = 0.35


def throughput(bench: Path) -> float:
    """Measured sphere-steps per second per core in ./study bench's bench.json (layout.Paths.bench_json)
    if it ran, else the default."""
    if bench.is_file():
        value = json.loads(bench.read_text()).get("sphere_steps_per_s_core", {}).get("settled")
        if value:
            return float(value)
    return DEFAULT_THROUGHPUT


def core_hours(cfg: Config, profile: str, test: str, shape: int, rate: float | None = None) -> tuple[float, float]:
    """Estimated core-hours of (one fill, one run after the fill) at `rate` sphere-steps/s/core
    (None: DEFAULT_THROUGHPUT)."""
    r = rig_values(cfg, test, profile)
    tpl = clumps.template(cfg, shape)
    corn = cfg["materials"]["corn"]
    dt = cfg["numerics"]["dt_rayleigh_fraction"] * elastic.rayleigh_time(tpl[:, 3].min(), corn["density_kg_m3"],
                                                                 corn["shear_modulus_pa"], corn["poisson"])
    vol = clumps.mass_properties(tpl, 1.0, cell=tpl[:, 3].min() / 12)["volume_m3"]
    if test == "bucket":
        fill = r["length_mm"] * r["width_mm"] * r["fill_height_mm"] * 1e-9
        discharge = 2.5 * math.sqrt(r["fill_height_mm"] / 100.0)
        t = OUTFLOW_S + RETAINED * (discharge - OUTFLOW_S)
    else:
        fill = math.pi * (r["cylinder_diameter_mm"] / 2) ** 2 * r["fill_height_mm"] * 1e-9
        t = (r["fill_height_mm"] + r["lift_clearance_mm"]) * 1e-3 / r["lift_speed_m_s"] + 0.5
    per_s = kernel_count(fill, vol) * len(tpl) / dt / (rate or DEFAULT_THROUGHPUT) / 3600.0
    return FILL_S * per_s, t * per_s


def run_core_hours(cfg: Config, profile: str, test: str, shape: int, rate: float | None = None) -> float:
    """Estimated core-hours of one design run (with its fill, or its share: doe.fill)."""
    fill, run = core_hours(cfg, profile, test, shape, rate)
    if cfg["doe"]["fill"] == "shared":
        return run + RESETTLE_S / FILL_S * fill + fill / cfg["profiles"][profile]["doe_points"]
    return fill + run


def design_core_hours(cfg: Config, profile: str,
                      rate: float | None = None) -> tuple[dict[tuple[str, int], float], float]:
    """{(test, shape): core-hours per run} and the total over the design and its replicates (shared
    fills included), at `rate` (core_hours)."""
    prof = cfg["profiles"][profile]
    per_run = {(t, s): run_core_hours(cfg, profile, t, s, rate) for t in TESTS for s in prof["shapes"]}
    return per_run, sum(per_run.values()) * (prof["doe_points"] + replicates(cfg, profile))


SEQUENTIAL_BUDGET = 16            # ./study calibrate --budget default [design points]


def calibration_core_hours(cfg: Config, profile: str, shape: int, budget: int = SEQUENTIAL_BUDGET,
                           scale: Mapping[str, float] | None = None, rate: float | None = None) -> tuple[float, float]:
    """(Latin hypercube of the profile's doe_points, sequential calibration of `budget` points) core-hours
    of one shape on both tests (doe.fill as configured) at `rate` (core_hours); scale {test: factor}
    multiplies the estimate of each test (reference_ratios)."""
    per_point = sum(run_core_hours(cfg, profile, t, shape, rate) * (scale or {}).get(t, 1.0) for t in TESTS)
    return per_point * cfg["profiles"][profile]["doe_points"], per_point * budget



def paper_calibration(cfg: Config, shape: int = 2, workers: Sequence[int] = (16, 64),
                      rate: float | None = None) -> dict[str, Any]:
    """Paper-scale calibration of one shape on both tests, both ways: {"lhs_points", "sequential_budget",
    "estimated": {"lhs_core_h", "sequential_core_h"}, "scaled_by_reference_runs": the same with
    reference_ratios applied (None without reference runs), "reference_ratios", "workers"}; wall time
    on N workers = core-h / N (one run per worker, the runs many more than N); at `rate` (core_hours)."""
    def both(scale: Mapping[str, float] | None) -> dict[str, float]:
        lhs, seq = calibration_core_hours(cfg, "paper", shape, scale=scale, rate=rate)
        return {"lhs_core_h": lhs, "sequential_core_h": seq}
    ratios = reference_ratios(cfg, shape, rate)
    return {"shape": shape, "lhs_points": cfg["profiles"]["paper"]["doe_points"], "sequential_budget": SEQUENTIAL_BUDGET,
            "estimated": both(None), "scaled_by_reference_runs": both(ratios) if ratios else None,
            "reference_ratios": ratios, "workers": list(workers)}


def reference_ratios(cfg: Config, shape: int, rate: float | None = None) -> dict[str, float]:
    """{test: measured / estimated core-hours} of the `shape` reference runs of the study's material in its
    reference folder (core.reference.usable; their mean over the points run; tests without one are left
    out): how far the estimate is off at paper scale (estimated at `rate`, core_hours). Measured = the
    run's cpu_s, which counts a shared machine's contention too."""
    out = {}
    for test in TESTS:
        runs = [d for d in sorted(reference_dir(cfg).glob(f"{test}_*_s{shape}")) if (d / RESULT).is_file()]
        ratios = [read_json(d / RESULT)["cpu_s"] / 3600.0
                  / run_core_hours(cfg, read_json(d / PARAMS)["explicit"]["profile"], test, shape, rate)
                  for d in reference.usable(cfg, runs)]
        if ratios:
            out[test] = sum(ratios) / len(ratios)
    return out
