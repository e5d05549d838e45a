"""JSON files of a run or a results folder: atomic writes, NaN checks."""
import json
import math
from pathlib import Path
from typing import Any

from core import atomic


def write_json(path: str | Path, obj: Any) -> None:
    """Write `obj` as JSON via a file of this process beside it and a rename (core.atomic), so readers never see half a file."""
    atomic.write_text(path, json.dumps(obj, indent=1, default=_plain) + "\n")


def _plain(x: Any) -> Any:
    """JSON fallback for numpy scalars and arrays."""
    if hasattr(x, "tolist"):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def read_json(path: str | Path) -> Any:
    return json.loads(Path(path).read_text())


def has_nan(obj: Any) -> bool:
    """True if any number inside `obj` (nested dicts/lists) is NaN or infinite."""
    if isinstance(obj, float):
        return not math.isfinite(obj)
    if isinstance(obj, dict):
        return any(has_nan(v) for v in obj.values())
    if isinstance(obj, (list, tuple)):
        return any(has_nan(v) for v in obj)
    return False


def nan_to_null(obj: Any) -> Any:
    """`obj` (nested dicts/lists) with NaN and infinite numbers replaced by None (JSON null)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: nan_to_null(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [nan_to_null(v) for v in obj]
    return obj
