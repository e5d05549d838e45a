"""The kept runs (reference/) count only for a study of their material: a config of another grain (here a
denser corn, or another friction pair) gets a line per folder and none of the corn runs; [study]
reference_dir is checked."""
import copy

import pytest

from core import config, layout, reference
from core.params import material_hash
from core.schema import ConfigError
from doe import calibrate_mf, cost
from postproc import rig_check

CORN = config.load()


def other(change):
    cfg = copy.deepcopy(CORN)
    change(cfg)
    return cfg


DENSER = other(lambda c: c["materials"]["corn"].update(density_kg_m3=1300.0))
ROUGHER = other(lambda c: c["pairs"]["corn-corn"].update(static=0.3))


def test_the_material_hash_follows_the_material_only():
    assert material_hash(DENSER) != material_hash(CORN) != material_hash(ROUGHER)
    assert material_hash(other(lambda c: c["materials"]["corn"].update(source="another text"))) == material_hash(CORN)
    assert material_hash(other(lambda c: c["doe"].update(seed=1))) == material_hash(CORN)


def test_the_corn_study_reads_the_committed_runs():
    assert rig_check.references(CORN, 2)["bucket"]["table2"] and cost.reference_ratios(CORN, 2)
    assert calibrate_mf.reference_folders(CORN, 2, layout.reference_dir(CORN) / "none")


@pytest.mark.parametrize("cfg", [DENSER, ROUGHER], ids=["density", "friction"])
def test_another_material_gets_a_line_per_folder_and_no_corn_run(cfg, capsys):
    assert rig_check.reference_runs(cfg, 2) == []
    assert cost.reference_ratios(cfg, 2) == {}
    assert calibrate_mf.reference_folders(cfg, 2, layout.reference_dir(cfg) / "none") == []
    lines = capsys.readouterr().out.splitlines()
    folder = layout.reference_dir(cfg) / "bucket_table2_s2"
    line = f"[reference] {folder}: material {material_hash(CORN)}, the study's {material_hash(cfg)}: not used"
    assert line in lines and all(x.startswith("[reference] ") and x.endswith(": not used") for x in lines)


def test_an_unrecorded_folder_is_not_used(tmp_path, capsys):
    (tmp_path / "run").mkdir()
    assert reference.usable(CORN, [tmp_path / "run"]) == []
    assert "material unrecorded" in capsys.readouterr().out


@pytest.mark.parametrize("value", ["README.md", " "])
def test_reference_dir_must_name_a_folder(value):
    cfg = other(lambda c: c["study"].update(reference_dir=value))
    with pytest.raises(ConfigError) as e:
        config.check(cfg)
    assert e.value.key == "study.reference_dir" and "relative to the project folder" in str(e.value)


def test_reference_dir_is_required():
    cfg = other(lambda c: c["study"].pop("reference_dir"))
    with pytest.raises(ConfigError) as e:
        config.check(cfg)
    assert e.value.key == "study.reference_dir"
