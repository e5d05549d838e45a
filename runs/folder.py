"""A run folder: made and marked by the parent, which writes params.json (with a fresh run
token) before YADE starts; the child writes result.json carrying the same token.

A run counts (`finished`) only with a result.json that passes its rig's schema
(core.result_schema: types, finiteness, required keys) and whose token is the one of its
params.json, so a result written by a process of an earlier attempt is never counted; it
is current when its params.json also has the physics hash the config gives now."""
import json
import shutil
import uuid
from pathlib import Path
from typing import Any, Mapping

from core import names, result_schema
from core.config import ROOT
from core.jsonio import read_json, write_json
from core.schema import ConfigError


def new_token() -> str:
    """A run token: unique per attempt."""
    return uuid.uuid4().hex


def prepare(run_dir: str | Path, doc: Mapping[str, Any], attempt: int = 0) -> str:
    """Fresh run folder for `doc` (core.params.child_input): marker, params.json with a new token;
    old results removed, a previous attempt's log kept as log.attempt<k>.txt. Returns the token."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / names.MARKER).write_text("a run folder of the corn DEM study (./study)\n")
    log = run_dir / names.LOG
    if log.exists():
        shutil.move(log, run_dir / f"log.attempt{attempt}.txt")
    for name in names.RUN_FILES:
        (run_dir / name).unlink(missing_ok=True)
    token = new_token()
    write_json(run_dir / names.PARAMS, {**doc, "run_token": token})
    return token


def read(run_dir: str | Path, name: str) -> Any:
    """A JSON file of a run folder, or None when missing or unreadable."""
    try:
        return read_json(Path(run_dir) / name)
    except (OSError, json.JSONDecodeError):
        return None


def schema_name(doc: Mapping[str, Any]) -> str:
    """The result schema of a run from its params.json: the fill of a save_fill run, else its
    script's ("any", the keys every run writes, for a script without one, e.g. the bench)."""
    name = "fill" if doc["params"].get("save_fill") else doc.get("script", doc["rig"])
    return name if name in result_schema.SCHEMAS else "any"


def problem(run_dir: str | Path) -> str | None:
    """Why the result of a run does not count, or None when it does."""
    params = read(run_dir, names.PARAMS)
    path = Path(run_dir) / names.RESULT
    if not isinstance(params, dict) or "run_token" not in params:
        return f"{Path(run_dir) / names.PARAMS}: missing or not written by ./study"
    if not path.is_file():
        return f"{path}: missing"
    try:
        result = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        return f"{path}: not readable JSON ({e})"
    if not isinstance(result, dict) or result.get("run_token") != params["run_token"]:
        return f"{path}: not written by the process this runner started for it (run token differs)"
    try:
        result_schema.check(schema_name(params), result, path)
    except result_schema.BadResult as e:
        return str(e)
    return None


REUSED_FROM = "reused_from"   # params.json key of a run copied from another folder (adopt): that folder
NOT_INPUT = ("run_id", "run_token", REUSED_FROM)   # params.json keys that name a run, not what it simulates


def input_key(doc: Mapping[str, Any]) -> str:
    """What a params.json (or core.params.child_input) document simulates, as a comparable string:
    all of it but the run's name, token and origin."""
    return json.dumps({k: v for k, v in doc.items() if k not in NOT_INPUT}, sort_keys=True)


def adopt(run_dir: str | Path, source: str | Path, run_id: str) -> None:
    """Make run_dir a copy of the finished run folder `source` (same input): every file copied,
    params.json renamed to run_id with REUSED_FROM = source; the token stays the source's, so
    the copied result.json counts as this run's."""
    run_dir, source = Path(run_dir), Path(source)
    run_dir.mkdir(parents=True, exist_ok=True)
    for name in names.RUN_FILES:
        (run_dir / name).unlink(missing_ok=True)
    params = read(source, names.PARAMS)
    shutil.copytree(source, run_dir, dirs_exist_ok=True, ignore=shutil.ignore_patterns(names.PARAMS))
    write_json(run_dir / names.PARAMS, {**params, "run_id": run_id, REUSED_FROM: str(source)})


def finished(run_dir: str | Path) -> bool:
    """The run's result.json counts (problem() is None)."""
    return problem(run_dir) is None


def current(run_dir: str | Path, physics_hash: str) -> bool:
    """A finished run made with this physics hash (core.params.child_input)."""
    return finished(run_dir) and (read(run_dir, names.PARAMS) or {}).get("physics_hash") == physics_hash


def state(run_dir: str | Path, physics_hash: str) -> str:
    """Why a run does not count: 'not run', 'failed: <why>' or 'stale' (made with another physics input)."""
    params = read(run_dir, names.PARAMS)
    if params is None:
        return "not run"
    if params.get("physics_hash") == physics_hash:
        return f"failed: {problem(run_dir) or 'no result'}"
    return "stale: params.json differs from its table row or physics config"


def check_out(path: str | Path, force: bool = False) -> Path:
    """A folder `./study run-one --out` may write into: not /, the home folder or the project,
    and when not empty a run folder of this project (its marker file), unless `force`."""
    path = Path(path).resolve()
    forbidden = {Path("/"), Path.home().resolve(), ROOT, ROOT.parent}
    if path in forbidden:
        raise ConfigError("--out", str(path), "a folder of its own for the run (not /, the home folder or the project)")
    if force or not path.exists():
        return path
    if not path.is_dir():
        raise ConfigError("--out", str(path), "a folder (this is a file)")
    if any(path.iterdir()) and not (path / names.MARKER).is_file():
        raise ConfigError("--out", str(path), "an empty folder or a run folder of this project "
                          f"(no {names.MARKER} marker here; --force to use it anyway)")
    return path
