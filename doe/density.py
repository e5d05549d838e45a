"""`./study density`: adjust the corn particle density so the loose bucket fill
reaches a target bulk density (§DEM material properties initialization).

Bulk density = packing fraction x particle density, and the packing of a
rained fill hardly depends on the particle density, so one step
rho' = rho x target / bulk is taken, then a second fill at rho' checks it.
Writes results/<profile>/density/density.json: per shape the fills, the
adjusted density and the bulk density it reached. A profile uses it when its
`particle_density` is "adjusted".
"""
from typing import Any, Callable, Iterable

from core import names
from core.jsonio import read_json, write_json
from core.params import child_input
from core.schema import ConfigError
from core.study import Study
from runs.launch import RunFailed, run_one
from runs.watch import Limits


def fill(study: Study, shape: int, density: float, name: str) -> dict[str, Any]:
    """One loose bucket fill at `density` [kg/m3] into density/<name>; returns its result.json."""
    cfg, out = study.config, study.paths.density / name
    explicit = {"profile": study.profile, "shape": int(shape), "seed": int(cfg["doe"]["seed"]),
                "density_kg_m3": float(density)}
    rc = run_one(child_input(cfg, "bucket", explicit, name, "density"), out, Limits.of(cfg))
    if rc != 0:
        raise RunFailed(f"density fill failed (exit {rc}); log: {out / names.LOG}")
    return read_json(out / names.RESULT)


def adjust(study: Study, shapes: Iterable[int], target: float,
           log: Callable[[str], Any] = print) -> dict[str, dict[str, float]]:
    """Adjusted particle density per shape for bulk density `target` [kg/m3]; writes density.json."""
    rho = study.config["materials"]["corn"]["density_kg_m3"]
    table: dict[str, dict[str, float]] = {}
    for shape in shapes:
        first = fill(study, shape, rho, f"s{shape}_table3")
        adjusted = rho * target / first["fill_bulk_density_kg_m3"]
        check = fill(study, shape, adjusted, f"s{shape}_adjusted")
        table[str(shape)] = {"target_bulk_density_kg_m3": target, "table3_particle_density_kg_m3": rho,
                             "table3_fill_bulk_density_kg_m3": first["fill_bulk_density_kg_m3"],
                             "adjusted_particle_density_kg_m3": adjusted,
                             "adjusted_fill_bulk_density_kg_m3": check["fill_bulk_density_kg_m3"]}
        log(f"[density] {shape}-sphere: fill {first['fill_bulk_density_kg_m3']:.0f} kg/m3 at {rho:.0f}; "
            f"adjusted particle density {adjusted:.0f} kg/m3 -> fill {check['fill_bulk_density_kg_m3']:.0f} "
            f"(target {target:.0f})")
    write_json(study.paths.density_json, table)
    return table


def profile_density(study: Study, shape: int) -> float | None:
    """Particle density [kg/m3] the study profile's runs use for `shape`: None = Table 3 (the config's),
    else the adjusted one from density.json (ConfigError if `./study density` has not run)."""
    profile = study.profile
    if study.config["profiles"][profile]["particle_density"] == "table3":
        return None
    path = study.paths.density_json
    table = read_json(path) if path.is_file() else {}
    if str(shape) not in table:
        raise ConfigError(f"profiles.{profile}.particle_density", "adjusted",
                          f"only with {path} for shape {shape}: run ./study density --profile {profile} first")
    return table[str(shape)]["adjusted_particle_density_kg_m3"]
