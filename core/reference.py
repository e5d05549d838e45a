"""Runs kept in the repository (layout.reference_dir): each folder of them records the material it
belongs to, so that a study of another grain (another config) does not use them.

material.json = {"material_hash": core.params.material_hash of the config the run was made with,
"tables": the tables hashed, "project": the commit that recorded it (core.versions, once per process)[, "made_with": how that config
differed from the study's it is filed under]}. params.json and result.json stay as the run wrote them.
"""
import copy
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

from core import names
from core.jsonio import read_json, write_json
from core.names import DEFAULT_ROLLING, DEFAULT_WALL_SPIN, PAIRS, SUFFIX
from core.params import MATERIAL_TABLES, material_hash
from core.versions import versions


def record(folder: str | Path, digest: str, made_with: list[str] | None = None) -> None:
    """Write folder/material.json with the material hash `digest` (and `made_with`: the differences
    from the study's config, see made_with())."""
    doc = {"material_hash": digest, "tables": list(MATERIAL_TABLES), "project": versions()["project"]}
    write_json(Path(folder) / names.MATERIAL, {**doc, **({"made_with": made_with} if made_with else {})})


def recorded(folder: str | Path) -> str | None:
    """The material hash folder/material.json records, or None (no record)."""
    path = Path(folder) / names.MATERIAL
    return read_json(path).get("material_hash") if path.is_file() else None


def usable(cfg: Mapping[str, Any], folders: Iterable[Path], log: Callable[[str], Any] = print) -> list[Path]:
    """The folders of `folders` that record the study's material hash, in order; one line for each
    other one (its folder, its hash, the study's), which is not used."""
    study, out = material_hash(cfg), []
    for folder in folders:
        digest = recorded(folder)
        if digest == study:
            out.append(folder)
        else:
            log(f"[reference] {folder}: material {digest or 'unrecorded'}, the study's {study}: not used")
    return out


def made_with(cfg: Mapping[str, Any], doc: Mapping[str, Any]) -> tuple[str, list[str]]:
    """(material hash, differences) of the config the run of params.json `doc` was made with: `cfg`'s
    material tables with the values the run recorded in their place (its set-up's materials, numerics
    and clumps; its pair, density and time-step parameters not set explicitly; the kernel is not
    recorded, `cfg`'s is taken); differences = ["table.key = its value (the study's: value)", ...]."""
    made = copy.deepcopy({t: cfg[t] for t in MATERIAL_TABLES})
    params, setup, explicit = doc["params"], doc.get("setup", {}), doc.get("explicit", {})
    for name, values in setup.get("materials", {}).items():
        made["materials"][name].update(values)
    if "numerics" in setup:
        made["numerics"].update({"rolling_model": DEFAULT_ROLLING, "wall_spin": DEFAULT_WALL_SPIN, **setup["numerics"]})
    for shape, spheres in setup.get("clumps_mm", {}).items():
        made["clumps"][shape]["spheres_mm"] = spheres
    for key, (table, name, field) in {"density_kg_m3": ("materials", "corn", "density_kg_m3"),
                                      "dt_rayleigh_fraction": ("numerics", None, "dt_rayleigh_fraction"),
                                      **{f"{p}_{s}": ("pairs", pair, field) for p, pair in PAIRS.items()
                                         for s, field in SUFFIX.items()}}.items():
        if key in params and key not in explicit:
            (made[table][name] if name else made[table])[field] = params[key]
    now = {t: cfg[t] for t in MATERIAL_TABLES}
    return material_hash(made), [f"{path} = {a!r} (the study's: {b!r})" for path, a, b in _differences(made, now)]


def _differences(made: Any, cfg: Any, prefix: str = "") -> Iterator[tuple[str, Any, Any]]:
    """(dotted key, made value, cfg value) of the leaves where the nested dicts differ."""
    for key in sorted(set(made) | set(cfg)) if isinstance(made, dict) and isinstance(cfg, dict) else ():
        a, b = made.get(key), cfg.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            yield from _differences(a, b, f"{prefix}{key}.")
        elif a != b:
            yield f"{prefix}{key}", a, b
