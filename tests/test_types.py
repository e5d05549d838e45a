"""The type hints of the typed layers (core, runs, doe) hold: mypy (Debian python3-mypy, mypy.ini) finds no error,
and mypy.ini makes every function there annotated (an unannotated def is an error)."""
import configparser
import subprocess

import pytest

from conftest import ROOT

PYTHON = "/usr/bin/python3"        # Debian's interpreter, where python3-mypy installs mypy
PACKAGES = ("core", "runs", "doe")


def test_mypy_finds_no_error_in_the_typed_layers():
    if subprocess.run([PYTHON, "-c", "import mypy"], capture_output=True).returncode != 0:
        pytest.skip(f"mypy is not installed for {PYTHON} (Debian package python3-mypy; ./install_deps.sh installs it)")
    p = subprocess.run([PYTHON, "-m", "mypy", *PACKAGES], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


def test_mypy_ini_requires_every_function_of_the_typed_layers_annotated():
    ini = configparser.ConfigParser()
    ini.read(ROOT / "mypy.ini")
    for package in PACKAGES:
        sections = [s for s in ini.sections()
                    if f"{package}.*" in (p.strip() for p in s.removeprefix("mypy-").split(","))]
        assert sections, f"mypy.ini: no [mypy-{package}.*] section"
        assert any(ini.getboolean(s, "disallow_untyped_defs", fallback=False) for s in sections), package
