"""The type hints of the typed layers (core, runs, doe) hold: mypy (Debian python3-mypy, mypy.ini) finds no error."""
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
