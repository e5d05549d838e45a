"""Load and check config/study.toml (one config, checked at start-up)."""
import hashlib
import tomllib
from pathlib import Path
from typing import Any

from core.names import PROFILES, SCALED_RIGS
from core.schema import SPEC, ConfigError

ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = ROOT / "config"
CONFIG_PATH = CONFIG_DIR / "study.toml"
Config = dict[str, Any]      # the checked config (load): study.toml's tables plus _dir, _path, _hash


def load(path: str | Path | None = None) -> Config:
    """Return the checked config as a dict; raise ConfigError naming the bad key.

    path: default config/study.toml (cli.main reads --config or $STUDY_CONFIG). Relative data
    files named in it (lab.bucket_profile_csv) are looked up next to it.
    """
    path = Path(path or CONFIG_PATH).resolve()
    if not path.is_file():
        raise ConfigError("--config", str(path), "an existing TOML file")
    try:
        cfg = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(str(path), "<file>", f"valid TOML ({e})") from None
    cfg["_dir"] = str(path.parent)
    check(cfg)
    cfg["_path"] = str(path)
    cfg["_hash"] = hashlib.sha256(path.read_bytes()).hexdigest()[:12]
    return cfg


def check(cfg: Config) -> None:
    """Schema check plus the rules that relate several fields."""
    SPEC("", {k: v for k, v in cfg.items() if not k.startswith("_")})
    an = cfg["analysis"]
    if an["p_enter"] > an["p_leave"]:
        raise ConfigError("analysis.p_enter", an["p_enter"], f"<= analysis.p_leave ({an['p_leave']})")
    for k, (lo, hi) in cfg["doe"]["bounds"].items():
        if lo >= hi:
            raise ConfigError(f"doe.bounds.{k}", [lo, hi], "[low, high] with low < high, both in [0, 1]")
    for name in PROFILES:
        if name not in cfg["profiles"]:
            raise ConfigError(f"profiles.{name}", None, "a table: smoke, quick and paper are required")
    for name, prof in cfg["profiles"].items():
        for s in prof["shapes"]:
            if str(s) not in cfg["clumps"]:
                raise ConfigError(f"profiles.{name}.shapes", s, f"one of the clump templates {sorted(int(k) for k in cfg['clumps'])}")
        for rig in SCALED_RIGS:
            check_rig(cfg, f"profiles.{name}.{rig}", rig_values(cfg, rig, name))
        check_sequential(cfg, name, prof)
    for rpm_key, table in (("lab.pile_aor_deg", cfg["lab"]["pile_aor_deg"]),
                           ("paper_dem.pile_aor_deg", cfg["paper_dem"]["pile_aor_deg"])):
        n = len(cfg["rigs"]["auger"]["pile_masses_kg"])
        for rpm, angles in table.items():
            if len(angles) != n:
                raise ConfigError(f"{rpm_key}.{rpm}", angles, f"{n} angles, one per rigs.auger.pile_masses_kg")
    reference = cfg["study"]["reference_dir"]
    if not reference.strip() or (ROOT / reference).exists() and not (ROOT / reference).is_dir():
        raise ConfigError("study.reference_dir", reference, f"a folder, relative to the project folder {ROOT} or "
                          "absolute (a missing one: no reference runs yet)")
    if not data_path(cfg, cfg["lab"]["bucket_profile_csv"]).is_file():
        raise ConfigError("lab.bucket_profile_csv", cfg["lab"]["bucket_profile_csv"],
                          f"a CSV file relative to {cfg.get('_dir', CONFIG_DIR)}")


def data_path(cfg: Config, name: str) -> Path:
    """A data file named in the config, relative to the config's folder."""
    return Path(cfg.get("_dir", CONFIG_DIR)) / name


def check_rig(cfg: Config, key: str, r: dict[str, Any]) -> None:
    """Geometric consistency of one rig's values `r` after overrides; errors name `key`.<field>
    (or the bare field when `key` is empty, as for run parameters)."""
    def name(field: str) -> str:
        return f"{key}.{field}" if key else field
    if "fill_height_mm" in r:
        h = r.get("height_mm", r.get("cylinder_height_mm"))
        if r["fill_height_mm"] > h:
            raise ConfigError(name("fill_height_mm"), r["fill_height_mm"], f"<= the rig height ({h} mm)")
    if "cell_mm" in r:
        lab = cfg["rigs"]["bucket"]["length_mm"]
        if r["length_mm"] > lab:
            raise ConfigError(name("length_mm"), r["length_mm"],
                              f"<= rigs.bucket.length_mm ({lab} mm), the length the lab profile covers")
        cells = r["length_mm"] / r["cell_mm"]
        if abs(cells - round(cells)) > 1e-9:
            raise ConfigError(name("length_mm"), r["length_mm"], f"a whole number of cell_mm ({r['cell_mm']} mm) cells")
    if "flight_diameter_mm" in r:
        if not r["shaft_diameter_mm"] < r["flight_diameter_mm"] < r["tube_inner_diameter_mm"]:
            raise ConfigError(name("flight_diameter_mm"), r["flight_diameter_mm"],
                              "shaft_diameter_mm < flight_diameter_mm < tube_inner_diameter_mm")
        if r["intake_length_mm"] >= r["length_mm"]:
            raise ConfigError(name("intake_length_mm"), r["intake_length_mm"], f"< length_mm ({r['length_mm']})")
    if r.get("screw_stl") and not data_path(cfg, r["screw_stl"]).is_file():
        raise ConfigError(name("screw_stl"), r["screw_stl"], f"an STL file (relative to {cfg.get('_dir', CONFIG_DIR)})")
    if "anchor_side_mm" in r and r["anchor_side_mm"] * 2 ** 0.5 >= r["cylinder_diameter_mm"]:
        raise ConfigError(name("anchor_side_mm"), r["anchor_side_mm"],
                          f"a square that fits in the cylinder (< {r['cylinder_diameter_mm'] / 2 ** 0.5:.1f} mm)")


def check_sequential(cfg: Config, name: str, prof: dict[str, Any]) -> None:
    """A profile calibrating sequentially has its `sequential` table, a clump template for its shape
    and a budget of at least its initial points."""
    seq, key = prof.get("sequential"), f"profiles.{name}.sequential"
    if prof["calibration"] == "sequential" and seq is None:
        raise ConfigError(key, None, 'a table {shape, init, budget, check} (calibration = "sequential" needs it)')
    if seq is None:
        return
    if str(seq["shape"]) not in cfg["clumps"]:
        raise ConfigError(f"{key}.shape", seq["shape"], f"one of the clump templates {sorted(int(k) for k in cfg['clumps'])}")
    if seq["budget"] < seq["init"]:
        raise ConfigError(f"{key}.budget", seq["budget"], f"an integer >= {key}.init ({seq['init']})")
    keep = seq.get("keep_runs")
    if keep is not None and (not keep.strip() or ".." in Path(keep).parts):
        raise ConfigError(f"{key}.keep_runs", keep, "a folder relative to study.reference_dir (without '..'), or absolute")


def sequential(cfg: Config, profile: str) -> dict[str, Any] | None:
    """The profile's sequential calibration settings {shape, init, budget, check[, seed_sd_deg,
    seed_sd_source, keep_runs]}, or None for a profile without them."""
    return cfg["profiles"][profile].get("sequential")


def replicates(cfg: Config, profile: str) -> int:
    """Replicates at the design centre per test and shape of `profile` (its own value, else [doe])."""
    return cfg["profiles"][profile].get("replicates", cfg["doe"]["replicates"])


def rig_values(cfg: Config, rig: str, profile: str) -> dict[str, Any]:
    """The rig's config values with the profile's overrides applied (no 'source')."""
    values = {k: v for k, v in cfg["rigs"][rig].items() if k != "source"}
    values.update(cfg["profiles"][profile].get(rig, {}))
    return values


def scale_notes(cfg: Config, rig: str, profile: str) -> dict[str, list[Any]]:
    """What the profile changed from the full-size rig: {key: [paper value, used value]}."""
    base = cfg["rigs"].get(rig, {})
    over = cfg["profiles"][profile].get(rig, {})
    return {k: [base[k], v] for k, v in over.items() if base.get(k) != v}
