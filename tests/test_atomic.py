"""core.atomic: a file or a step's folder is replaced whole or not at all."""
import os

import pandas as pd
import pytest

from core import atomic
from core.jsonio import read_json, write_json


def test_a_failed_write_keeps_the_old_file_and_leaves_nothing_beside_it(tmp_path, monkeypatch):
    path = tmp_path / "calibrate.json"
    write_json(path, {"points": 8})
    monkeypatch.setattr(os, "replace", lambda *a: (_ for _ in ()).throw(OSError(28, "No space left on device")))
    with pytest.raises(OSError):
        write_json(path, {"points": 16})
    with pytest.raises(OSError):
        atomic.write_csv(tmp_path / "rounds.csv", pd.DataFrame({"round": [0]}))
    assert read_json(path) == {"points": 8} and sorted(p.name for p in tmp_path.iterdir()) == ["calibrate.json"]


@pytest.mark.parametrize("exchange", [True, False])
def test_swap_dir_replaces_a_folder_whole(tmp_path, monkeypatch, exchange):
    target = tmp_path / "analysis"
    target.mkdir()
    (target / "old.csv").write_text("old")
    if not exchange:                                      # a filesystem without RENAME_EXCHANGE
        monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    new = atomic.aside(target)
    (new / "mse.csv").write_text("new")
    atomic.swap_dir(new, target)
    assert [p.name for p in tmp_path.iterdir()] == ["analysis"] and os.listdir(target) == ["mse.csv"]


def test_a_swap_interrupted_between_its_renames_is_restored(tmp_path):
    target = tmp_path / "batch"
    target.mkdir()
    (target / "bucket_s1.table").write_text("description\n")
    os.rename(target, tmp_path / "batch.old-4242")       # as swap_dir's fallback leaves it when killed there
    atomic.restore(target)
    assert (target / "bucket_s1.table").read_text() == "description\n"


def test_aside_removes_the_folders_of_dead_writers_only(tmp_path):
    target = tmp_path / "report"
    dead = tmp_path / "report.tmp-999999999"
    alive = tmp_path / f"report.tmp-{os.getppid()}"
    dead.mkdir(), alive.mkdir()
    new = atomic.aside(target)
    assert new.name == f"report.tmp-{os.getpid()}" and not dead.exists() and alive.exists()
