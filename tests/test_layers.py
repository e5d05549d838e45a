"""Data flows one way down: each package imports only packages of lower layers (README, Layout).

    core (config, schema, names, parameters)  <  physics, geometry, measure (surface profile, angles, mass
    flow, MSE)  <  postproc (analysis and report)  <  runs  <  doe  <  bench  <  export (the calibrated
    material for other codes)  <  cli  <  analyses (of the kept reference runs: they may import anything
    below them, nothing imports them);  yade_scripts (the YADE child) may import core, physics, geometry
    and measure, and nothing imports it (runs starts it by path)."""
import ast
import importlib
import pkgutil
from pathlib import Path

import pytest

from conftest import ROOT

LAYER = {"core": 0, "physics": 1, "geometry": 1, "measure": 1, "postproc": 2, "runs": 3, "doe": 4, "bench": 5, "export": 6, "cli": 7,
         "analyses": 8}
CHILD = "yade_scripts"
CHILD_MAY_IMPORT = {"core", "physics", "geometry", "measure"}
PACKAGES = (*LAYER, CHILD)


def modules():
    """(package, module path) of every project module."""
    return [(pkg, path) for pkg in PACKAGES for path in sorted((ROOT / pkg).glob("*.py"))]


def project_imports(path):
    """Top-level project packages a module imports (anywhere in it, lazy imports included)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                 else [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level else [])
        found |= {n.split(".")[0] for n in names if n.split(".")[0] in PACKAGES}
    return found


@pytest.mark.parametrize("pkg, path", modules(), ids=lambda x: str(x.relative_to(ROOT)) if isinstance(x, Path) else x)
def test_imports_point_down(pkg, path):
    for other in project_imports(path) - {pkg}:
        if pkg == CHILD:
            assert other in CHILD_MAY_IMPORT, f"{path.relative_to(ROOT)} (the YADE child) imports {other}"
        else:
            assert other != CHILD and LAYER[other] < LAYER[pkg], \
                f"{path.relative_to(ROOT)} (layer {LAYER[pkg]}) imports {other} (layer {LAYER.get(other, 'child')})"


@pytest.mark.parametrize("pkg", list(LAYER))
def test_every_module_imports(pkg):
    """Every module of the non-YADE layers imports in a plain Python process (no import cycles)."""
    for info in pkgutil.iter_modules([str(ROOT / pkg)]):
        importlib.import_module(f"{pkg}.{info.name}")


def test_the_child_reads_no_config():
    """The YADE child reads its params.json only: no module of it loads config/study.toml."""
    for path in (ROOT / CHILD).glob("*.py"):
        text = path.read_text()
        assert "config.load" not in text and "tomllib" not in text and "from core import config" not in text, path.name
