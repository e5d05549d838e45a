"""`./study table4` (doe.table4): the runs of paper Table 4 at one parameter set, and how a pile run
travels between machines before it finishes: its latest checkpoint kept beside the finished runs,
resumed from on a new machine, replaced by the run once it finishes."""
import json
from pathlib import Path

import numpy as np
import pytest

from conftest import study
from test_result_schema import GOOD, RUN
from core import config, names
from core.jsonio import write_json
from core.params import child_input, steel_from_acrylic
from doe import committed, table4
from doe.keeper import Keeper
from postproc.table4 import table4_dir

CFG = config.load()


def test_the_table2_campaign_reuses_the_committed_stream_and_names_its_runs():
    """At Table 2 each committed stream is found under its own name by the run key the campaign computes
    (both speeds are committed by now); each pile replays its speed's kept stream to the config's four masses;
    a calibrated point brings its steel."""
    streams = table4.stream_specs(CFG, "paper", 2, table4.TABLE2, None, None)
    assert list(streams) == ["stream_250_t2", "stream_450_t2"]
    found = committed.finished_runs(CFG, table4_dir(CFG))
    keys = {n: committed.run_key(child_input(CFG, rig, ex, n)) for n, (rig, ex) in streams.items()}
    kept = {n for n in streams if (table4_dir(CFG) / n / "result.json").is_file()}
    assert "stream_450_t2" in kept and all(found.get(keys[n]) == table4_dir(CFG) / n for n in kept)
    assert all(keys[n] not in found for n in set(streams) - kept)
    assert table4.kept_streams(CFG, streams, table4_dir(CFG)) == kept   # their piles start at once
    assert list(table4.stream_specs(CFG, "paper", 2, table4.TABLE2, None, None, ["450"])) == ["stream_450_t2"]
    piles = table4.pile_specs(CFG, "paper", 2, table4.TABLE2, None, None, 2, Path("/elsewhere/table4"))
    assert list(piles) == ["pile_250_t2_seed1", "pile_250_t2_seed2", "pile_450_t2_seed1", "pile_450_t2_seed2"]
    doc = child_input(CFG, *piles["pile_450_t2_seed2"], "pile_450_t2_seed2")
    assert doc["params"]["stream_file"] == "/elsewhere/table4/stream_450_t2/stream.npz" and doc["params"]["seed"] == 2
    assert doc["params"]["pile_masses_kg"] == CFG["rigs"]["pile"]["pile_masses_kg"]
    point = {"cc_stat": 0.3, "cc_roll": 0.02, "ca_stat": 0.4, "ca_roll": 0.05}
    rig, ex = table4.pile_specs(CFG, "paper", 2, "nearest", point, None, 1, "/k")["pile_250_nearest_seed1"]
    p = child_input(CFG, rig, ex, "pile_250_nearest_seed1")["params"]       # every key a parameter of the pile rig
    assert p["cc_stat"] == 0.3 and p["cp_stat"] == steel_from_acrylic(CFG, 0.4, 0.05)["cp_stat"]


def test_a_pile_run_has_no_wall_limit_but_its_heartbeat(tmp_path, monkeypatch):
    """A 40 kg pour takes days in hourly checkpoints: runner.run_timeout_s would end it (and count it as
    failed) every 8 h; the heartbeat's stall limit still holds. Other rigs keep the wall limit."""
    from runs import launch
    from runs.watch import Limits
    pile = child_input(CFG, "pile", {"profile": "smoke", "stream_file": "/a/stream_450_t2/stream.npz"}, "p")
    assert pile["timeout_s"] is None and child_input(CFG, "bucket", {"profile": "smoke"}, "b")["timeout_s"] \
        == CFG["runner"]["run_timeout_s"]
    assert pile["params"]["pile_masses_kg"] == CFG["profiles"]["smoke"]["pile"]["pile_masses_kg"]    # minutes, not days
    seen = []
    monkeypatch.setattr(launch, "run_yade", lambda *a: seen.append(a[6]) or 0)
    launch.run_one(pile, tmp_path / "p", Limits.of(CFG))
    launch.run_one(child_input(CFG, "bucket", {"profile": "smoke"}, "b"), tmp_path / "b", Limits.of(CFG))
    assert seen == [Limits(None, CFG["runner"]["stall_timeout_s"]), Limits.of(CFG)]


def test_an_input_file_is_matched_by_its_folder_and_name():
    """A run committed on another machine (another absolute stream path) is the same run."""
    doc = child_input(CFG, "pile", {"profile": "smoke", "stream_file": "/a/b/stream_450_t2/stream.npz"}, "x")
    moved = {**doc, "params": {**doc["params"], "stream_file": "/c/stream_450_t2/stream.npz"}}
    other = {**doc, "params": {**doc["params"], "stream_file": "/c/stream_250_t2/stream.npz"}}
    assert committed.run_key(doc) == committed.run_key(moved) != committed.run_key(other)


def fake_pile_run(run_dir, doc, t_s, token="tok"):
    """A pile run folder killed after its checkpoint at pour time t_s [s], with its 10 kg pile measured."""
    run_dir.mkdir(parents=True, exist_ok=True)
    write_json(run_dir / names.PARAMS, {**doc, "run_token": token})
    np.savez_compressed(run_dir / names.CHECKPOINT_NPZ, book=json.dumps({"t": t_s}), params=json.dumps(doc["params"]))
    np.savez(run_dir / "pile_10.npz", centres=np.zeros((3, 3), np.float32), radii=np.ones(3, np.float32))


def test_an_unfinished_pile_run_travels_with_its_checkpoint(tmp_path):
    doc = child_input(CFG, "pile", {"profile": "smoke", "shape": 1, "stream_file": str(tmp_path / "s" / "stream.npz")}, "p")
    kept, logs = tmp_path / "kept", []
    keeper = Keeper(CFG, kept, "./study table4", log=logs.append)
    first = tmp_path / "machine1" / "p"
    fake_pile_run(first, doc, 4.0)
    assert keeper.commit([(first, doc)]) == []                       # nothing finished ...
    assert sorted(p.name for p in (kept / "p").iterdir()) == ["checkpoint.npz", "command.txt", "material.json",
                                                            "params.json", "pile_10.npz"]        # ... but it travels
    assert "checkpoint kept" in logs[-1] and committed.finished_runs(CFG, kept) == {}
    logs.clear()
    keeper.commit([(first, doc)])
    assert not logs                                                    # the same checkpoint: not written again

    fresh, later = tmp_path / "machine2" / "p", tmp_path / "machine3" / "p"
    fake_pile_run(later, doc, 9.0)
    assert committed.reuse(CFG, [(fresh, doc), (later, doc)], kept, logs.append) == 0
    assert committed.checkpoint_time(fresh / names.CHECKPOINT_NPZ) == 4.0 and (fresh / "pile_10.npz").is_file()
    assert committed.checkpoint_time(later / names.CHECKPOINT_NPZ) == 9.0        # a later one of its own stays
    assert len(logs) == 1 and "resumes from the checkpoint" in logs[0]

    write_json(later / names.RESULT, {**GOOD["pile"], **RUN, "run_token": "tok"})      # machine 3 finishes it
    assert keeper.commit([(later, doc)]) == [kept / "p"]
    assert (kept / "p" / names.RESULT).is_file() and (kept / "p" / "pile_10.npz").is_file()
    assert committed.checkpoint_time(kept / "p" / names.CHECKPOINT_NPZ) == 9.0
    assert committed.checkpoints(CFG, kept) == {} and len(committed.finished_runs(CFG, kept)) == 1


@pytest.mark.parametrize("args, field, allowed", [
    (["--at", "nowhere"], "--at", "t2 (the paper's Table 2) or a validation point of"),
    (["--seeds", "0"], "--seeds", "an integer >= 1"), (["--shape", "7"], "--shape", "one of the clump templates"),
    (["--rpm", "300"], "--rpm", "one of ['250', '450']"), (["--threads", "0"], "--threads", "an integer in [1, ")])
def test_bad_input_is_refused_before_anything_runs(tmp_path, args, field, allowed):
    r = study("--results", tmp_path, "table4", *args)
    assert r.returncode == 2 and f"bad input: {field} = " in r.stderr and args[1] in r.stderr and allowed in r.stderr, r.stderr
    assert not (tmp_path / "paper").exists()
