"""The analyses of the kept runs (analyses/): each imports and has a main(); the cheap ones give, from the
committed runs, the output committed beside them, and write it headed by the project commit."""
import importlib
import pkgutil

import pytest

from conftest import ROOT
from core import config, layout

CFG = config.load()
MODULES = [m.name for m in pkgutil.iter_modules([str(ROOT / "analyses")]) if m.name != "common"]


@pytest.mark.parametrize("name", MODULES)
def test_every_analysis_imports_without_side_effects(name):
    module = importlib.import_module(f"analyses.{name}")
    assert callable(module.main) and module.__doc__


@pytest.mark.parametrize("name", ["seed_noise", "set_check"])
def test_a_cheap_analysis_gives_its_committed_output(name):
    module = importlib.import_module(f"analyses.{name}")
    committed = (layout.reference_dir(CFG) / module.OUT).read_text().splitlines()
    body = committed[1:] if committed[0].startswith("# python3 -m") else committed
    assert module.report(CFG).splitlines() == body


def test_an_analysis_writes_its_output_with_the_commit(tmp_path, capsys):
    from analyses import seed_noise
    from core.versions import versions
    out = tmp_path / "noise.txt"
    seed_noise.main(["--out", str(out)])
    first, *rest = out.read_text().splitlines()
    assert first == f"# python3 -m analyses.seed_noise at project commit {versions()['project']}"
    assert rest == seed_noise.report(CFG).splitlines() and "pooled sd 2.09 deg" in capsys.readouterr().out


def test_material_record_leaves_recorded_folders_and_names_what_differs(tmp_path):
    """A run made with another [numerics] records that config's hash and the difference; a recorded one is kept."""
    import shutil
    from analyses import material_record
    from core import reference
    from core.params import material_hash
    src = layout.reference_dir(CFG) / "rolling_model" / "quick_s2"
    for name in ("bucket_edem_seed11", "bucket_cdt_seed11"):
        shutil.copytree(src / name, tmp_path / name, ignore=shutil.ignore_patterns("material.json"))
    reference.record(tmp_path / "bucket_cdt_seed11", "kept")
    done = {f.name: (digest, diff) for f, digest, diff in material_record.record_all(CFG, tmp_path)}
    assert list(done) == ["bucket_edem_seed11"] and reference.recorded(tmp_path / "bucket_cdt_seed11") == "kept"
    digest, diff = done["bucket_edem_seed11"]
    assert digest != material_hash(CFG) and diff == ["numerics.rolling_model = 'edem_standard' (the study's: 'cdt')"]
    assert reference.recorded(tmp_path / "bucket_edem_seed11") == digest


def test_anchor_estimators_recompute_todays_angle_from_the_snapshots():
    """analyses.anchor_estimators reads today's anchor angle back from each kept snapshot (float32 centres), and
    its text ends with the issue's verdict on each new estimator."""
    from analyses import anchor_estimators
    full, quick = (anchor_estimators.table(CFG, p) for p in (anchor_estimators.FULL, anchor_estimators.QUICK))
    assert len(full) >= 2 and len(quick) >= 6
    assert full.dev_deg.max() < 1e-3 and quick.dev_deg.max() < 1e-3
    verdict = anchor_estimators.report(CFG).splitlines()[-1]
    assert verdict.startswith("verdict") and all(f"{e}: " in verdict for e in anchor_estimators.NEW)
