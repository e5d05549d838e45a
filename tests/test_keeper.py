"""doe.keeper: runs kept in the repository as they finish, reused on a new machine, and the wall time of the
invocations that made them carried with them (a session killed at its end counts up to its last kept run)."""
import shutil

import numpy as np
import pytest

from conftest import ROOT
from core import config, names
from core.layout import kept_dir, reference_dir
from core.schema import ConfigError
from core.jsonio import read_json
from doe import committed, keeper
from postproc.report_data import wall_seconds
from runs import folder

CFG = config.load()
RUN = ROOT / "reference/calibrate_vs_lhs/quick_s2/calibrate/runs/bucket_s2_r00_00"   # a finished quick run


def finished_run(where):
    """A copy of a committed finished run (params.json, result.json) with a particle snapshot."""
    run = where / RUN.name
    shutil.copytree(RUN, run)
    (run / names.MATERIAL).unlink()
    (run / names.PROFILE_CSV).write_text("x_mm,h_sim_mm\n2.5,40.0\n7.5,38.0\n")
    return run, read_json(run / names.PARAMS)


def test_a_finished_run_is_kept_with_its_command_and_the_wall_log(tmp_path):
    run, doc = finished_run(tmp_path / "machine1")
    log = tmp_path / "machine1" / "wall.log"
    log.write_text("inv1 1000 start\ninv1 1100 calibrate\n")
    kept = tmp_path / "kept"
    with keeper.Keeper(CFG, kept, "./run_all.sh", log).keeping([(run, doc)]) as reused:
        assert reused == 0
    copy = kept / RUN.name
    assert {f.name for f in copy.iterdir()} >= {"params.json", "result.json", "material.json", "command.txt", "profile.csv"}
    assert read_json(copy / names.RESULT) == read_json(run / names.RESULT)          # unchanged: its token ties it
    text = (copy / committed.COMMAND).read_text()
    assert "./run_all.sh" in text and f"./study run-one bucket --profile quick --shape 2 --set seed={doc['explicit']['seed']}" in text
    lines = (kept / "wall.log").read_text().splitlines()
    assert lines[:2] == ["inv1 1000 start", "inv1 1100 calibrate"] and lines[2].startswith("inv1 ") and lines[2].endswith(f"kept {RUN.name}")
    assert log.read_text().splitlines()[-1] == lines[2]                              # the results' log has it too
    assert keeper.Keeper(CFG, kept, "x", log).commit([(run, doc)]) == []              # kept once


def test_a_new_machine_copies_the_kept_run_and_sums_both_invocations(tmp_path):
    run, doc = finished_run(tmp_path / "machine1")
    first = tmp_path / "machine1" / "wall.log"
    first.write_text("inv1 1000 start\ninv1 1100 calibrate\n")
    kept = tmp_path / "kept"
    keeper.Keeper(CFG, kept, "./run_all.sh", first).commit([(run, doc)])
    killed = float((kept / "wall.log").read_text().split()[-3])                     # inv1 was killed after this
    fresh = tmp_path / "machine2" / RUN.name                                         # same run, not made yet
    second = tmp_path / "machine2" / "wall.log"
    second.parent.mkdir()
    second.write_text("inv2 5000 start\n")
    with keeper.Keeper(CFG, kept, "./run_all.sh", second).keeping([(fresh, doc)]) as reused:
        assert reused == 1 and folder.current(fresh, doc["physics_hash"])
    assert read_json(fresh / names.RESULT)["aor_deg"] == read_json(run / names.RESULT)["aor_deg"]
    assert wall_seconds(second, kept / "wall.log") == (killed - 1000) + 0.0          # inv2 kept nothing new yet
    with (second).open("a") as f:
        f.write("inv2 5600 report\n")
    assert wall_seconds(second, kept / "wall.log") == (killed - 1000) + 600


def test_the_snapshot_is_kept_compact_and_the_report_reads_it(tmp_path):
    import meshio
    from postproc.report_data import run_particles
    run, doc = finished_run(tmp_path / "machine1")
    centres = np.random.default_rng(1).uniform(0, 0.1, (50, 3))
    radii = np.full(50, 0.004)
    meshio.write_points_cells(str(run / names.SNAPSHOT), centres, [("vertex", np.arange(50).reshape(-1, 1))],
                              point_data={"radius": radii, "kernel": np.arange(50) // 2})
    keeper.Keeper(CFG, tmp_path / "kept", "how").commit([(run, doc)])
    z = np.load(tmp_path / "kept" / RUN.name / names.PARTICLES_NPZ)
    assert np.allclose(z["centres"], centres, atol=1e-7) and np.allclose(z["radii"], radii)

    class Inputs:
        root = tmp_path / "kept"
    c, r = run_particles(Inputs, {"run_dir": RUN.name})
    assert np.allclose(c, centres, atol=1e-7) and np.allclose(r, radii)


def test_keep_runs_names_a_folder_under_the_reference_dir_and_bad_values_are_named(tmp_path, config_copy):
    assert kept_dir(CFG, "quick", 2) == reference_dir(CFG) / "default_run" / "quick_s2"
    assert kept_dir(CFG, "smoke", 2) is None
    path = config_copy(('keep_runs = "default_run"', 'keep_runs = "../elsewhere"'))
    with pytest.raises(ConfigError, match="keep_runs"):
        config.load(path)
