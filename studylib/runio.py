"""Run folders: atomic JSON files, software versions, finished/failed state."""
import json
import math
import os
import platform
import subprocess
import sys
from importlib import import_module
from pathlib import Path

from studylib.config import ROOT


def write_json(path, obj):
    """Write `obj` as JSON via a temporary file and rename, so readers never see half a file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1, default=_plain) + "\n")
    os.replace(tmp, path)


def _plain(x):
    """JSON fallback for numpy scalars and arrays."""
    if hasattr(x, "tolist"):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def read_json(path):
    return json.loads(Path(path).read_text())


def has_nan(obj):
    """True if any number inside `obj` (nested dicts/lists) is NaN or infinite."""
    if isinstance(obj, float):
        return not math.isfinite(obj)
    if isinstance(obj, dict):
        return any(has_nan(v) for v in obj.values())
    if isinstance(obj, (list, tuple)):
        return any(has_nan(v) for v in obj)
    return False


def git_commit():
    """Project commit (with '+dirty' when the work tree has changes), or 'unknown'."""
    try:
        rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                             text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return (rev + ("+dirty" if dirty else "")) or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def versions():
    """Versions of Python, the project and every scientific package that is importable."""
    out = {"python": sys.version.split()[0], "platform": platform.platform(), "project": git_commit()}
    if "yade" in sys.modules:
        out["yade"] = sys.modules["yade"].config.version
    for mod in ("numpy", "scipy", "pandas", "statsmodels", "matplotlib", "meshio", "distributed"):
        try:
            out[mod] = import_module(mod).__version__
        except ImportError:
            pass
    return out


def same_params(run_dir, explicit, physics):
    """params.json of the run holds exactly these explicit parameters and physics hash."""
    try:
        params = read_json(Path(run_dir) / "params.json")
    except (OSError, ValueError):
        return False
    return params.get("explicit") == explicit and params.get("physics_hash") == physics


def made_with(run_dir, explicit, physics):
    """A finished run (is_finished) made with these explicit parameters and physics hash."""
    return is_finished(run_dir) and same_params(run_dir, explicit, physics)


def is_finished(run_dir):
    """A run counts only with a result.json free of NaN next to its params.json."""
    run_dir = Path(run_dir)
    if not (run_dir / "result.json").is_file() or not (run_dir / "params.json").is_file():
        return False
    try:
        return not has_nan(read_json(run_dir / "result.json"))
    except json.JSONDecodeError:
        return False
