"""Software versions a result was made with (the project commit, Python, packages, YADE)."""
import platform
import subprocess
import sys
from functools import lru_cache
from importlib import import_module

from core.config import ROOT

PACKAGES = ("numpy", "scipy", "pandas", "statsmodels", "matplotlib", "meshio", "distributed", "sklearn", "SALib")


def git_commit() -> str:
    """Project commit (with '+dirty' when the work tree has changes), or 'unknown'."""
    try:
        rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                             text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return (rev + ("+dirty" if dirty else "")) or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


CHILD_PACKAGES = ("numpy", "meshio")     # what a YADE run uses besides YADE


@lru_cache(maxsize=2)
def versions(packages: tuple[str, ...] = PACKAGES) -> dict[str, str]:
    """Versions of Python, the project, YADE (inside a YADE process) and each of `packages` that is
    importable (once per process)."""
    out = {"python": sys.version.split()[0], "platform": platform.platform(), "project": git_commit()}
    if "yade" in sys.modules:
        out["yade"] = sys.modules["yade"].config.version
    for mod in packages:
        try:
            out[mod] = import_module(mod).__version__
        except (ImportError, AttributeError):
            pass
    return dict(out)
