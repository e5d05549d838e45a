"""Schema of config/study.toml and the checks that name a bad key.

A spec is a tree of small checker objects. `check(tree, spec)` returns nothing
and raises ConfigError("key.path", value, "what is allowed") on the first bad
value, so the user sees exactly which field to fix.
"""
import math
from typing import Any, Callable, Collection, Iterable, Mapping, Protocol

from core.names import PROFILE_RIGS, PROFILES, ROLLING_MODELS, SURFACES, WALL_SPINS


class ConfigError(ValueError):
    """A config or parameter value outside what the study allows."""

    def __init__(self, key: str | None, value: Any, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key} = {value!r}: allowed {allowed}")


def _bound(x: float) -> str:
    """A range end as text: integers in full (a seed's 2147483597, not 2.14748e+09)."""
    return str(x) if isinstance(x, int) else f"{x:g}"


class Check(Protocol):
    """What every checker of a spec is: describe() the values it allows, call it on (key, value)."""

    def describe(self) -> str: ...

    def __call__(self, key: str, v: Any) -> None: ...


class Num:
    """A real number in [lo, hi] (None = unbounded); integer=True for ints."""

    def __init__(self, lo: float | None = None, hi: float | None = None, integer: bool = False,
                 lo_open: bool = False) -> None:
        self.lo, self.hi, self.integer, self.lo_open = lo, hi, integer, lo_open

    def describe(self) -> str:
        kind = "an integer" if self.integer else "a number"
        if self.lo is None and self.hi is None:
            return kind
        lo = "-inf" if self.lo is None else _bound(self.lo)
        hi = "inf" if self.hi is None else _bound(self.hi)
        return f"{kind} in {'(' if self.lo_open else '['}{lo}, {hi}]"

    def __call__(self, key: str, v: Any) -> None:
        ok_type = isinstance(v, int) if self.integer else isinstance(v, (int, float))
        if isinstance(v, bool) or not ok_type or (not self.integer and not math.isfinite(v)):
            raise ConfigError(key, v, self.describe())
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            raise ConfigError(key, v, self.describe())
        if self.hi is not None and v > self.hi:
            raise ConfigError(key, v, self.describe())


class Str:
    """A string, optionally one of `choices`."""

    def __init__(self, choices: Collection[str] | None = None) -> None:
        self.choices = choices

    def describe(self) -> str:
        return f"one of {sorted(self.choices)}" if self.choices else "a string"

    def __call__(self, key: str, v: Any) -> None:
        if not isinstance(v, str) or (self.choices and v not in self.choices):
            raise ConfigError(key, v, self.describe())


class Vec:
    """A list of `n` items (n=None: any non-empty length) each checked by `item`."""

    def __init__(self, item: Check, n: int | None = None) -> None:
        self.item, self.n = item, n

    def describe(self) -> str:
        size = f"{self.n} " if self.n else "non-empty "
        return f"a list of {size}items, each {self.item.describe()}"

    def __call__(self, key: str, v: Any) -> None:
        if not isinstance(v, list) or (self.n and len(v) != self.n) or not v:
            raise ConfigError(key, v, self.describe())
        for i, x in enumerate(v):
            self.item(f"{key}[{i}]", x)


class Table:
    """A TOML table with fixed `fields`; `each` checks every key of an open map."""

    def __init__(self, fields: Mapping[str, Check] | None = None, each: Check | None = None,
                 optional: Iterable[str] = (), key_pattern: Callable[[str], bool] | None = None) -> None:
        self.fields, self.each = fields or {}, each
        self.optional, self.key_pattern = set(optional), key_pattern

    def describe(self) -> str:
        return "a table with keys " + ", ".join(sorted(self.fields)) if self.fields else "a table"

    def __call__(self, key: str, v: Any) -> None:
        if not isinstance(v, dict):
            raise ConfigError(key, v, self.describe())
        prefix = f"{key}." if key else ""
        for k in self.fields:
            if k not in v and k not in self.optional:
                raise ConfigError(prefix + k, None, f"a value: the key is required ({self.fields[k].describe()})")
        for k, x in v.items():
            if k in self.fields:
                self.fields[k](prefix + k, x)
            elif self.each is not None:
                if self.key_pattern and not self.key_pattern(k):
                    raise ConfigError(prefix + k, x, f"a key that is {self.key_pattern.__doc__}")
                self.each(prefix + k, x)
            else:
                raise ConfigError(prefix + k, x, f"no such key (known: {', '.join(sorted(self.fields))})")


class Sphere(Vec):
    """[x, y, z, r] in mm with r > 0."""

    def __init__(self) -> None:
        super().__init__(Num(), 4)

    def describe(self) -> str:
        return "[x_mm, y_mm, z_mm, radius_mm] with radius_mm > 0"

    def __call__(self, key: str, v: Any) -> None:
        super().__call__(key, v)
        POS(f"{key}[3] (radius_mm)", v[3])


def partial(base: Table) -> Table:
    """Override table: any subset of `base`'s fields, each checked like the base."""
    return Table(base.fields, optional=base.fields)


def _positive_int_key(k: str) -> bool:
    """a positive integer (the number of spheres)"""
    return k.isdigit() and int(k) > 0


def _rpm_key(k: str) -> bool:
    """a speed in rpm: a positive integer such as 250"""
    return _positive_int_key(k)


FRACTION = Num(0.0, 1.0)
POS = Num(0.0, None, lo_open=True)
NONNEG = Num(0.0)
SRC = Str()
TRIPLE = Vec(POS, 3)
PER_RPM = Table(each=POS, key_pattern=_rpm_key)
PER_RPM_LIST = Table(each=Vec(Num(0.0, 90.0)), key_pattern=_rpm_key)

SHAPE = Num(1, None, integer=True)

MATERIAL = Table({"source": SRC, "density_kg_m3": POS, "shear_modulus_pa": POS, "poisson": Num(0.0, 0.5)})
PAIR = Table({"source": SRC, "static": FRACTION, "rolling": FRACTION, "restitution": Num(0.0, 1.0, lo_open=True),
              "restitution_measured": Num(0.0, 1.0, lo_open=True)})
CLUMP = Table({"source": SRC, "spheres_mm": Vec(Sphere())})

RIGS = {
    "drop": Table({"source": SRC, "shape": SHAPE, "drop_height_mm": POS, "target": Str(SURFACES + ("bed",)), "duration_cap_s": POS}),
    "roll": Table({"source": SRC, "shape": SHAPE, "launch_speed_m_s": POS, "target": Str(SURFACES), "settle_s": POS,
                   "duration_cap_s": POS}),
    "slide": Table({"source": SRC, "shape": SHAPE, "incline_deg": Num(0.0, 60.0), "target": Str(SURFACES), "settle_s": POS,
                    "observe_s": POS}),
    "bucket": Table({"source": SRC, "length_mm": POS, "width_mm": POS, "height_mm": POS, "fill_height_mm": POS,
                     "gate_speed_m_s": POS, "cell_mm": POS, "profile_band_mm": POS, "ke_stop_j_per_kg": POS,
                     "fill_time_cap_s": POS, "time_cap_s": POS}),
    "anchor": Table({"source": SRC, "cylinder_diameter_mm": POS, "cylinder_height_mm": POS, "fill_height_mm": POS,
                     "anchor_side_mm": POS, "anchor_wall_mm": POS, "anchor_tube_diameter_mm": POS,
                     "lift_speed_m_s": POS, "lift_until": Str(("free", "height")), "lift_clearance_mm": NONNEG,
                     "ke_stop_j_per_kg": POS,
                     "fill_time_cap_s": POS, "time_cap_s": POS}),
    "auger": Table({"source": SRC, "tube_inner_diameter_mm": POS, "flight_diameter_mm": POS,
                    "shaft_diameter_mm": POS, "pitch_mm": POS, "length_mm": POS, "intake_length_mm": POS,
                    "rpm": NONNEG, "feed_rate_kg_s": POS, "hopper_height_mm": POS, "plate_drop_mm": POS,
                    "plate_size_mm": POS, "sample_hz": POS, "steady_window_s": POS, "steady_tol": Num(0.0, 1.0),
                    "keep_pile": Str(("yes", "settled", "no", "stream")), "record_s": POS, "record_drop_mm": POS,
                    "pile_masses_kg": Vec(POS), "time_cap_s": POS,
                    "screw_stl": Str(), "stl_scale": POS}),
    "pile": Table({"source": SRC, "stream_file": Str(), "plate_size_mm": POS, "plate_drop_mm": POS, "pile_masses_kg": Vec(POS),
                   "replay_turn_deg": Num(0.0, 180.0), "replay_jitter_mm": NONNEG, "sample_hz": POS,
                   "steady_window_s": POS, "steady_tol": Num(0.0, 1.0), "checkpoint_s": POS,
                   "freeze": Num(0, 1, integer=True), "freeze_depth_kernels": POS, "freeze_speed_m_s": POS,
                   "time_cap_s": POS}),
}

REPLICATES_MAX = 50
REPLICATES = Num(0, REPLICATES_MAX, integer=True)
YADE_SEED_MAX = 2**31 - 1           # a YADE run's seed (core.params) is a C int
DOE_SEED = Num(0, YADE_SEED_MAX - REPLICATES_MAX, integer=True)   # the replicates run at doe.seed + 1 .. + replicates
CALIBRATIONS = ("sequential", "lhs")     # the chain ./run_all.sh runs for a profile (cli.chain)
SEQUENTIAL = Table({"shape": SHAPE, "init": Num(2, 1000, integer=True), "budget": Num(2, 10000, integer=True),
                    "check": Num(0, 1000, integer=True),
                    "seed_sd_deg": Table({"bucket_aor_deg": POS, "anchor_aor_deg": POS}), "seed_sd_source": SRC,
                    "keep_runs": Str()},
                   optional=("seed_sd_deg", "seed_sd_source", "keep_runs"))
BUDGET = Table({"wall_h": POS, "stretch_wall_h": POS, "reference_cpu_s": POS, "reference_profile": Str(PROFILES),
                "source": SRC})     # ./run_all.sh's wall time on a machine of that reference run (postproc.budget)
PROFILE = Table({"description": SRC, "shapes": Vec(Num(1, None, integer=True)),
                 "doe_points": Num(2, 1000, integer=True), "particle_density": Str(("table3", "adjusted")),
                 "calibration": Str(CALIBRATIONS), "sequential": SEQUENTIAL, "budget": BUDGET,
                 "replicates": REPLICATES, **{rig: partial(RIGS[rig]) for rig in PROFILE_RIGS}},
                optional=(*PROFILE_RIGS, "replicates", "sequential", "budget"))

METAMODEL = Table({"r2": Num(0.0, 1.0), "rmse": NONNEG, "terms": Vec(Str())})
BOUNDS = Table({k: Vec(FRACTION, 2) for k in ("cc_stat", "cc_roll", "ca_stat", "ca_roll")})

SPEC = Table({
    "study": Table({"name": SRC, "paper": SRC, "reference_dir": SRC}),
    "kernel": Table({"source": SRC, "height_mm": TRIPLE, "large_width_mm": TRIPLE, "large_depth_mm": TRIPLE,
                     "small_width_mm": TRIPLE, "small_depth_mm": TRIPLE, "mass_g": TRIPLE,
                     "moisture_pct_db": TRIPLE, "particle_density_kg_m3": TRIPLE, "bulk_density_kg_m3": TRIPLE,
                     "loose_fill_bulk_density_kg_m3": POS}),
    "materials": Table({k: MATERIAL for k in ("corn",) + SURFACES}),
    "pairs": Table({f"corn-{s}": PAIR for s in ("corn",) + SURFACES}),
    "steel_from_acrylic": Table({"source": SRC, "smooth_steel_static": POS, "smooth_steel_rolling": POS,
                                 "steel_plate_static": POS, "steel_plate_rolling": POS}),
    "clumps": Table(each=CLUMP, key_pattern=_positive_int_key),
    "numerics": Table({"source": SRC, "dt_rayleigh_fraction": Num(0.01, 0.5), "rolling_stiffness_factor": POS,
                       "clump_discretization": Num(5, 200, integer=True), "gravity_m_s2": POS,
                       "rolling_model": Str(ROLLING_MODELS), "wall_spin": Str(WALL_SPINS)}),
    "rigs": Table(RIGS),
    "lab": Table({"source": SRC, "bucket_aor_deg": Num(0.0, 90.0), "bucket_aor_sd_deg": NONNEG,
                  "anchor_aor_deg": Num(0.0, 90.0), "anchor_aor_sd_deg": NONNEG,
                  "anchor_positions": Num(4, 4, integer=True), "bucket_profile_csv": SRC,
                  "mass_flow_kg_s": PER_RPM, "mass_flow_sd_kg_s": PER_RPM, "mass_flow_r2": PER_RPM,
                  "pile_aor_deg": PER_RPM_LIST}),
    "paper_dem": Table({"source": SRC, "bucket_aor_deg": Num(0.0, 90.0), "anchor_aor_deg": Num(0.0, 90.0),
                        "bucket_rel_err_pct": NONNEG, "anchor_rel_err_pct": NONNEG, "mass_flow_kg_s": PER_RPM,
                        "pile_aor_deg": PER_RPM_LIST, "bucket_metamodel": METAMODEL,
                        "anchor_metamodel": METAMODEL,
                        "optimum": Table({k: FRACTION for k in ("cc_stat", "cc_roll", "ca_stat", "ca_roll")}),
                        "best_shape": Num(1, None, integer=True), "h_per_simulation_1_sphere": POS}),
    "doe": Table({"source": SRC, "seed": DOE_SEED, "fill": Str(("shared", "per_run")),
                  "bounds": BOUNDS, "replicates": REPLICATES}),
    "analysis": Table({"source": SRC, "p_enter": Num(0.0, 1.0, lo_open=True), "p_leave": Num(0.0, 1.0, lo_open=True),
                       "n_random": Num(100, 10**7, integer=True), "seed": Num(0, 2**32 - 1, integer=True),
                       "cv_folds": Num(2, 100, integer=True), "shape_height_scale_mm": POS,
                       "shape_angle_scale_deg": POS, "shape_cost_tie": Num(0.0, 1.0),
                       "gp_warp": Num(0.0, 1.0, lo_open=True)}),
    "runner": Table({"source": SRC, "run_timeout_s": POS, "stall_timeout_s": Num(10.0, None),
                     "retries": Num(0, 10, integer=True)}),
    "profiles": Table(each=PROFILE),
})
