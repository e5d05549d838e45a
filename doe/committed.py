"""Full-size runs kept in the repository (reference/), so that a calibration whose runs span many
machines resumes on a new one: each finished run is committed as it finishes, and a run whose
committed copy has the same rig, resolved parameters and physics hash is copied, not run again.

A committed run folder holds params.json and result.json (unchanged: the run token still ties them),
profile.csv where the run wrote one (the bucket's height profile: the analysis's MSE), material.json
(the material it belongs to: core.reference), command.txt (how it was made) and, where the run folder
had its final particle snapshot (particles.vtk), particles.npz: member-sphere centres [m] (float32,
(n, 3)), radii [m] (float32) and kernel ids (int32), ~1/3 of the VTK; likewise pile_<mass>.npz of each
pile snapshot (pile_<mass>.vtk: auger and pile rigs), and as they are the stream record (stream.npz: a pile
rig replays it) and the pile rig's checkpoint (checkpoint.npz: the pour continues from it).

A long pile run travels before it finishes: commit_checkpoint keeps an unfinished run's params.json, its
latest checkpoint.npz and the piles measured so far (pile_<mass>.npz) in dest/<run name>/ (no result.json:
nothing counts it), and reuse copies them into a run folder of the same run that has no newer checkpoint,
so that the run resumes from it (yade_scripts/pile_state.resume) on a new machine.
"""
import filecmp
import json
import shutil
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import meshio
import numpy as np
import pandas as pd

from core import names, reference
from core.config import Config
from core.jsonio import read_json
from core.names import FACTORS, TESTS
from core.params import material_hash, physics_hash, setup
from runs import folder

COMMAND = "command.txt"
RESPONSE = {test: f"{test}_aor_deg" for test in TESTS}


INPUT_FILES = ("stream_file", "fill_file")     # parameters naming an input file: matched by its folder and name


def run_key(doc: Mapping[str, Any]) -> str:
    """What a run simulates, for matching a committed run: rig, resolved parameters (an input file by its
    last folder and name, so that a run made on another machine matches), physics hash."""
    params = dict(doc.get("params") or {})
    for key in INPUT_FILES:
        if params.get(key):
            params[key] = "/".join(Path(str(params[key])).parts[-2:])
    return json.dumps({"rig": doc.get("rig"), "params": params, "physics_hash": doc.get("physics_hash")}, sort_keys=True)


def compact_particles(vtk: str | Path, npz: str | Path) -> None:
    """particles.npz (module doc) of a run's particles.vtk snapshot (point_data radius, kernel)."""
    mesh = meshio.read(vtk)
    np.savez_compressed(npz, centres=np.asarray(mesh.points, np.float32),
                        radii=np.asarray(mesh.point_data["radius"], np.float32),
                        kernel=np.asarray(mesh.point_data["kernel"], np.int32))


def is_kept(run_dir: str | Path, dest: str | Path) -> bool:
    """dest/<run name> is a committed copy of the run in run_dir: same run token, its result and material record."""
    target = Path(dest) / Path(run_dir).name
    mine, old = folder.read(run_dir, names.PARAMS) or {}, folder.read(target, names.PARAMS) or {}
    return (bool(mine.get("run_token")) and old.get("run_token") == mine.get("run_token")
            and (target / names.RESULT).is_file() and reference.recorded(target) is not None)


def commit(cfg: Config, run_dir: str | Path, dest: str | Path, command: str) -> Path:
    """Copy the finished run `run_dir` of the study `cfg` to dest/<run name>/ (module doc), written beside
    it and renamed so that no half-written copy is left; nothing when that copy exists with the same run
    token and its material record. Returns the committed folder."""
    run_dir, dest = Path(run_dir), Path(dest)
    target = dest / run_dir.name
    if is_kept(run_dir, dest):
        return target
    _write(cfg, run_dir, target, command, (names.PARAMS, names.RESULT, names.PROFILE_CSV, names.STREAM_NPZ,
                                             names.CHECKPOINT_NPZ))
    return target


def _write(cfg: Config, run_dir: Path, target: Path, command: str, files: Iterable[str]) -> None:
    """target = the `files` of run_dir that exist, its compact snapshots (module doc), command.txt and the
    material record; written beside target and renamed, so that no half-written copy is left."""
    tmp = target.with_name(f".{target.name}.partial")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for name in files:
        if (run_dir / name).is_file():
            shutil.copy2(run_dir / name, tmp / name)
    (tmp / COMMAND).write_text(command)
    reference.record(tmp, material_hash(cfg))
    if (run_dir / names.SNAPSHOT).is_file():
        compact_particles(run_dir / names.SNAPSHOT, tmp / names.PARTICLES_NPZ)
    for npz in sorted(run_dir.glob("pile_*.npz")):          # piles measured before a resume on this machine
        shutil.copy2(npz, tmp / npz.name)
    for vtk in sorted(run_dir.glob("pile_*.vtk")):
        compact_particles(vtk, tmp / f"{vtk.stem}.npz")
    shutil.rmtree(target, ignore_errors=True)
    tmp.rename(target)


def commit_checkpoint(cfg: Config, run_dir: str | Path, dest: str | Path, command: str) -> Path | None:
    """Keep the unfinished run `run_dir`'s latest checkpoint (module doc) in dest/<run name>/, unless that
    folder holds a finished run or the same checkpoint; returns the folder written, else None."""
    run_dir, target = Path(run_dir), Path(dest) / Path(run_dir).name
    mine, kept = run_dir / names.CHECKPOINT_NPZ, target / names.CHECKPOINT_NPZ
    if (not mine.is_file() or folder.finished(run_dir) or folder.finished(target)
            or (kept.is_file() and filecmp.cmp(mine, kept, shallow=False))):
        return None
    _write(cfg, run_dir, target, command, (names.PARAMS, names.CHECKPOINT_NPZ))
    return target


def checkpoint_time(path: str | Path) -> float:
    """The pour time [s] a pile checkpoint was taken at (-1 without one)."""
    if not Path(path).is_file():
        return -1.0
    with np.load(path) as data:
        return float(json.loads(str(data["book"]))["t"])


def finished_runs(cfg: Config, dest: str | Path) -> dict[str, Path]:
    """{run_key: folder} of the finished runs of the study's material committed under dest."""
    dest = Path(dest)
    found: dict[str, Path] = {}
    runs = [run for run in (sorted(dest.iterdir()) if dest.is_dir() else []) if folder.finished(run)]
    for run in reference.usable(cfg, runs):
        found.setdefault(run_key(folder.read(run, names.PARAMS)), run)
    return found


def checkpoints(cfg: Config, dest: str | Path) -> dict[str, Path]:
    """{run_key: folder} of the unfinished runs of the study's material whose checkpoint is kept under dest."""
    dest = Path(dest)
    runs = [run for run in (sorted(dest.iterdir()) if dest.is_dir() else [])
            if (run / names.CHECKPOINT_NPZ).is_file() and not folder.finished(run) and (run / names.PARAMS).is_file()]
    return {run_key(folder.read(run, names.PARAMS)): run for run in reference.usable(cfg, runs, log=lambda m: None)}


def reuse(cfg: Config, runs: Iterable[tuple[Path, Mapping[str, Any]]], dest: str | Path,
          log: Callable[[str], Any] = print) -> int:
    """Copy into each folder of `runs` [(run folder, its params.json doc)] not yet done the committed run
    of the same run_key (folder.adopt), else the kept checkpoint of that run when the folder has none as
    late (it resumes from it); returns how many runs were copied."""
    found, partial = finished_runs(cfg, dest), checkpoints(cfg, dest)
    reused = 0
    for run_dir, doc in runs:
        key = run_key(doc)
        if folder.current(run_dir, doc["physics_hash"]):
            continue
        if key in found:
            folder.adopt(run_dir, found[key], Path(run_dir).name)
            reused += 1
        elif key in partial and checkpoint_time(partial[key] / names.CHECKPOINT_NPZ) > checkpoint_time(
                Path(run_dir) / names.CHECKPOINT_NPZ):
            Path(run_dir).mkdir(parents=True, exist_ok=True)
            for f in [partial[key] / names.CHECKPOINT_NPZ, *sorted(partial[key].glob("pile_*.npz"))]:
                shutil.copy2(f, Path(run_dir) / f.name)
            log(f"[keep] {Path(run_dir).name} resumes from the checkpoint kept in {partial[key]} "
                f"(t = {checkpoint_time(partial[key] / names.CHECKPOINT_NPZ):.2f} s)")
    if reused:
        log(f"[keep] {reused} runs copied from the committed runs in {dest}: same parameters and physics")
    return reused


def physics(cfg: Config, doc: Mapping[str, Any]) -> str:
    """"current" when a params.json's physics hash is the one the config gives its parameters now,
    "unrecorded" for a params.json without its set-up (made before runs recorded it), else "other"."""
    if "setup" not in doc:
        return "unrecorded"
    return "current" if physics_hash(doc["params"], setup(cfg, doc["rig"], doc["params"])) == doc["physics_hash"] else "other"


def run_row(cfg: Config, run: Path) -> dict[str, Any]:
    """{rig, name, seed, factors..., aor_deg, cpu_s, profile, shape, physics} of a run folder with a result."""
    params, result = read_json(run / names.PARAMS), read_json(run / names.RESULT)
    p = params["params"]
    return {"rig": params["rig"], "name": run.name, "seed": int(p["seed"]), "profile": p["profile"],
            "shape": int(p["shape"]), **{f: float(p[f]) for f in FACTORS},
            "aor_deg": float(result["aor_deg"]), "cpu_s": float(result.get("cpu_s", np.nan)),
            "physics": physics(cfg, params)}


def runs_table(cfg: Config, folders: Iterable[str | Path], profile: str, shape: int) -> pd.DataFrame:
    """run_row of each bucket or anchor run folder (with params.json and result.json) of `profile` and
    `shape` whose physics is not "other" (a run of another set-up, e.g. another rolling model)."""
    rows = [run_row(cfg, Path(d)) for d in folders
            if (Path(d) / names.RESULT).is_file() and (folder.read(d, names.PARAMS) or {}).get("rig") in TESTS]
    table = pd.DataFrame(rows, columns=["rig", "name", "seed", "profile", "shape", *FACTORS, "aor_deg", "cpu_s",
                                        "physics"])
    return table[(table["profile"] == profile) & (table["shape"] == shape) & (table["physics"] != "other")]


def points(table: pd.DataFrame, decimals: int = 6) -> pd.DataFrame:
    """One row per (factors, seed) of a runs_table: the factors, seed, <test>_aor_deg (NaN where that
    rig has no run), cpu_s summed over the rigs."""
    if table.empty:
        return pd.DataFrame(columns=[*FACTORS, "seed", *RESPONSE.values(), "cpu_s"])
    t = table.assign(**{f: table[f].round(decimals) for f in FACTORS})
    wide = t.pivot_table(index=[*FACTORS, "seed"], columns="rig", values="aor_deg", aggfunc="mean")
    wide = wide.reindex(columns=list(TESTS)).rename(columns=RESPONSE)
    cost = t.groupby([*FACTORS, "seed"])["cpu_s"].sum().rename("cpu_s")
    return wide.join(cost).reset_index()


def low_runs(table: pd.DataFrame) -> dict[str, tuple[pd.DataFrame, np.ndarray]]:
    """{response: (factor DataFrame, angles (n,))} of a runs_table (the reduced-rig runs)."""
    return {RESPONSE[t]: (rows[list(FACTORS)].reset_index(drop=True), rows["aor_deg"].to_numpy())
            for t, rows in table.groupby("rig") if t in RESPONSE}


def pooled_seed_sd(table: pd.DataFrame) -> tuple[dict[str, float], dict[str, int]]:
    """({response: pooled sd over the points run at 2+ seeds}, {response: degrees of freedom}) of a
    points() table; a response without replicates is left out."""
    sds, dofs = {}, {}
    for r in RESPONSE.values():
        groups = [g[r].dropna().to_numpy() for _, g in table.groupby(list(FACTORS))]
        groups = [g for g in groups if len(g) >= 2]
        dof = sum(len(g) - 1 for g in groups)
        if dof:
            sds[r] = float(np.sqrt(sum(np.sum((g - g.mean()) ** 2) for g in groups) / dof))
            dofs[r] = dof
    return sds, dofs
