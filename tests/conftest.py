"""Shared helpers: run ./study as a user would, in temporary folders only."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def study(*args, env=None, timeout=1800):
    """Run `./study ARGS`; return the CompletedProcess."""
    full_env = dict(os.environ, **(env or {}))
    return subprocess.run([str(ROOT / "study"), *map(str, args)], capture_output=True,
                          text=True, env=full_env, cwd=ROOT, timeout=timeout)


def run_rig(out, rig, *sets, shape=None, profile="smoke"):
    """`./study run-one` with --set items; return result.json as a dict (asserts success)."""
    args = ["run-one", rig, "--profile", profile, "--out", out]
    if shape is not None:
        args += ["--shape", shape]
    for s in sets:
        args += ["--set", s]
    p = study(*args)
    assert p.returncode == 0, p.stdout + p.stderr
    return json.loads((Path(out) / "result.json").read_text())


@pytest.fixture
def config_copy(tmp_path):
    """Factory: a copy of config/ with text replacements applied; returns the TOML path."""
    def make(*replacements):
        dst = tmp_path / "config"
        shutil.copytree(ROOT / "config", dst, dirs_exist_ok=True)
        path = dst / "study.toml"
        text = path.read_text()
        for old, new in replacements:
            assert old in text, f"test anchor not found in config: {old!r}"
            text = text.replace(old, new, 1)
        path.write_text(text)
        return path
    return make
