"""A run folder: made and marked by the parent, which writes params.json (with a fresh run
token) before YADE starts; the child writes result.json carrying the same token.

A run counts (`finished`) only with a result.json free of NaN whose token is the one of
its params.json, so a result written by a process of an earlier attempt is never counted;
it is current when its params.json also has the physics hash the config gives now."""
import json
import shutil
import uuid
from pathlib import Path

from core import names
from core.jsonio import has_nan, read_json, write_json


def new_token():
    """A run token: unique per attempt."""
    return uuid.uuid4().hex


def prepare(run_dir, doc, attempt=0):
    """Fresh run folder for `doc` (runs.inputs.child_input): marker, params.json with a new token;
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


def read(run_dir, name):
    """A JSON file of a run folder, or None when missing or unreadable."""
    try:
        return read_json(Path(run_dir) / name)
    except (OSError, json.JSONDecodeError):
        return None


def finished(run_dir):
    """result.json free of NaN next to a params.json with the same run token."""
    params, result = read(run_dir, names.PARAMS), read(run_dir, names.RESULT)
    if not isinstance(params, dict) or not isinstance(result, dict) or has_nan(result):
        return False
    return result.get("run_token") == params.get("run_token") is not None


def current(run_dir, physics_hash):
    """A finished run made with this physics hash (runs.inputs.child_input)."""
    return finished(run_dir) and (read(run_dir, names.PARAMS) or {}).get("physics_hash") == physics_hash


def state(run_dir, physics_hash):
    """Why a run does not count: 'not run', 'failed' or 'stale' (made with another physics input)."""
    params = read(run_dir, names.PARAMS)
    if params is None:
        return "not run"
    if params.get("physics_hash") == physics_hash:
        return "failed"
    return "stale: params.json differs from its table row or physics config"
