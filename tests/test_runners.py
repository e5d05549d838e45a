"""Design, runners (yade-batch and Dask), restart after a kill, bad tables and NaN runs."""
import json
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, study
from doe import design
from runs import tables

BOUNDS = {"cc_stat": [0.1, 0.55], "cc_roll": [0.0, 0.1], "ca_stat": [0.1, 0.55], "ca_roll": [0.0, 0.1]}
SMALL = ("shapes = [1, 2]\ndoe_points = 3", "shapes = [1]\ndoe_points = 2")   # smoke: 1 shape x 2 points
ONE_REPLICATE = ("replicates = 3", "replicates = 1")


def test_design_is_pinned_for_a_seed():
    a = design.sample(BOUNDS, 27, 20190101)
    assert a.equals(design.sample(BOUNDS, 27, 20190101))
    assert not a.equals(design.sample(BOUNDS, 27, 1))
    assert a.iloc[0].tolist() == ["p01", 0.484332, 0.044631, 0.313556, 0.011368]
    for f, (lo, hi) in BOUNDS.items():           # Latin hypercube: one point per stratum of each factor
        strata = np.floor((a[f] - lo) / (hi - lo) * 27).clip(0, 26).astype(int)
        assert sorted(strata) == list(range(27))


def test_table_round_trip_and_malformed_rows(tmp_path):
    rows = design.table_rows(design.sample(BOUNDS, 3, 5), "bucket", 2, "smoke", 5)
    path = tables.write_table(tmp_path / "bucket_s2.table", rows)
    assert [r for _, r in tables.read_table(path)] == rows
    text = path.read_text().splitlines()
    path.write_text("\n".join(text[:2] + [text[2].rsplit(" ", 2)[0]] + text[3:]) + "\n")   # a row lacks 2 values
    with pytest.raises(ValueError, match=r"bucket_s2.table:3: 7 values for 9 columns"):
        tables.read_table(path)


def design_small(tmp_path, config_copy, *replacements):
    env = {"STUDY_CONFIG": str(config_copy(SMALL, ONE_REPLICATE, *replacements)),
           "STUDY_RESULTS": str(tmp_path / "results")}
    p = study("design", "--profile", "smoke", env=env)
    assert p.returncode == 0, p.stderr
    return env, tmp_path / "results" / "smoke"


@pytest.mark.parametrize("backend, fill", [("local", "shared"), ("dask", "per_run")])
def test_run_and_collect_complete_runs_csv(tmp_path, config_copy, backend, fill):
    env, root = design_small(tmp_path, config_copy, ('fill = "per_run"', f'fill = "{fill}"'))
    p = study("run", "--profile", "smoke", "--backend", backend, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "[run] 6/6 done, 0 failed" in p.stdout
    p = study("collect", "--profile", "smoke", env=env)
    assert p.returncode == 0, p.stderr
    runs = pd.read_csv(root / "runs.csv")
    assert sorted(runs.run_id) == ["anchor_s1_c1", "anchor_s1_p01", "anchor_s1_p02", "bucket_s1_c1", "bucket_s1_p01",
                                   "bucket_s1_p02"]
    shared = fill == "shared"                          # one fill per test and shape, made first, else none
    for test in ("bucket", "anchor"):
        assert (root / "fills" / f"{test}_s1_fill" / "fill.npz").is_file() == shared
    design = runs.point.str.startswith("p")              # the replicates at the centre pour their own fill
    assert ((runs[design].fill_sim_time_s < 0.1) == shared).all() and (runs[~design].fill_sim_time_s > 0.1).all()
    assert ((pd.read_csv(root / "cost.csv").fill_cpu_h > 0) == shared).all()
    assert runs[["aor_deg", "cpu_h"]].notna().all().all()
    assert runs.loc[runs.test == "bucket", "mse_mm2"].notna().all()
    again = study("run", "--profile", "smoke", "--backend", backend, env=env)     # nothing left to do
    assert "0 to run" in again.stdout and again.returncode == 0


def test_killed_run_is_rerun_and_finished_runs_are_kept(tmp_path, config_copy):
    env, root = design_small(tmp_path, config_copy)
    proc = subprocess.Popen([str(ROOT / "study"), "run", "--profile", "smoke", "--jobs", "1"],
                            env=dict(os.environ, **env), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    deadline = time.time() + 600
    while not list(root.glob("runs/*/result.json")) and time.time() < deadline:
        time.sleep(0.5)
    time.sleep(2.0)                                    # the second run is in flight now
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = {p.parent.name: p.stat().st_mtime for p in root.glob("runs/*/result.json")}
    assert 1 <= len(done_before) < 6
    p = study("run", "--profile", "smoke", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"{len(done_before)} already done, {6 - len(done_before)} to run" in p.stdout
    for name, mtime in done_before.items():           # finished runs were not run again
        assert (root / "runs" / name / "result.json").stat().st_mtime == mtime
    assert len(list(root.glob("runs/*/result.json"))) == 6


def test_nan_result_and_malformed_table_are_refused(tmp_path, config_copy):
    env, root = design_small(tmp_path, config_copy)
    assert study("run", "--profile", "smoke", env=env).returncode == 0
    res = root / "runs" / "bucket_s1_p01" / "result.json"
    data = json.loads(res.read_text())
    data["aor_deg"] = float("nan")
    res.write_text(json.dumps(data))                   # a run that wrote NaN
    p = study("collect", "--profile", "smoke", env=env)
    assert p.returncode == 1 and "bucket_s1_p01 (failed: " in p.stderr and "aor_deg" in p.stderr
    assert not (root / "runs.csv").exists()            # nothing half-written
    p = study("run", "--profile", "smoke", env=env)    # the NaN run is run again, not counted
    assert p.returncode == 0 and "5 already done, 1 to run" in p.stdout
    assert study("collect", "--profile", "smoke", env=env).returncode == 0
    runs = pd.read_csv(root / "runs.csv")
    assert len(runs) == 6 and runs["aor_deg"].notna().all()
    table = root / "batch" / "anchor_s1.table"
    table.write_text(table.read_text().replace("'smoke'", "'smoke' 99", 1))
    p = study("run", "--profile", "smoke", env=env)
    assert p.returncode == 2 and "anchor_s1.table:2" in p.stderr


def test_a_finished_run_of_the_same_input_is_copied_not_run_again(tmp_path):
    """./study calibrate's first round is the profile's design when their sizes agree: its runs
    are copied from results/<profile>/runs (same rig, parameters, seed and physics), others not."""
    from core import config, jsonio, names
    from runs import folder, runners
    cfg = config.load()
    point = design.sample(BOUNDS, 8, cfg["doe"]["seed"]).iloc[0].to_dict()
    seed = cfg["doe"]["seed"]
    root, pool = tmp_path / "calibrate", tmp_path / "runs"
    tables.write_table(root / "batch" / "anchor_s2_r00.table",
                       [design.run_row("anchor_s2_r00_00", 2, "quick", seed, point),
                        design.run_row("anchor_s2_r00_01", 2, "quick", seed, {**point, "cc_roll": 0.02})])
    jobs = runners.load_jobs(root)
    result = jsonio.read_json(ROOT / "reference/calibrate_vs_lhs/quick_s2/calibrate/runs/anchor_s2_r00_00/result.json")

    def pool_run(name, doc, finish=True):
        token = folder.prepare(pool / name, {**doc, "run_id": name})
        if finish:
            jsonio.write_json(pool / name / names.RESULT, {**result, "run_token": token})

    pool_run("anchor_s2_p01", jobs[0].doc(cfg))                                  # same input: copied
    pool_run("anchor_s2_p02", {**jobs[1].doc(cfg), "physics_hash": "other"})     # other physics: not
    pool_run("anchor_s2_p03", jobs[1].doc(cfg), finish=False)                    # not finished: not
    assert runners.reuse_finished(cfg, jobs, pool) == 1
    assert runners.is_done(jobs[0], cfg) and not runners.is_done(jobs[1], cfg)
    params = jsonio.read_json(jobs[0].run_dir / names.PARAMS)
    assert params["run_id"] == "anchor_s2_r00_00" and params[folder.REUSED_FROM] == str(pool / "anchor_s2_p01")
    assert jsonio.read_json(jobs[0].run_dir / names.RESULT) == jsonio.read_json(pool / "anchor_s2_p01" / names.RESULT)
    assert runners.reuse_finished(cfg, jobs, pool) == 0                          # done runs are left alone


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs 2 cores")
def test_run_one_on_yade_threads(tmp_path):
    """--threads N runs one simulation on N OpenMP threads (recorded in result.json) and gives back the same physics;
    a thread count outside [1, cores] is refused before anything is written."""
    one = study("run-one", "drop", "--profile", "smoke", "--out", tmp_path / "one")
    two = study("run-one", "drop", "--profile", "smoke", "--threads", "2", "--out", tmp_path / "two")
    assert one.returncode == two.returncode == 0, one.stderr + two.stderr
    a, b = (json.loads((tmp_path / d / "result.json").read_text()) for d in ("one", "two"))
    assert (a["threads"], b["threads"]) == (1, 2) and b["restitution"] == pytest.approx(a["restitution"], rel=1e-6)
    bad = study("run-one", "drop", "--profile", "smoke", "--threads", "0", "--out", tmp_path / "bad")
    assert bad.returncode == 2 and "--threads" in bad.stderr and "[1, " in bad.stderr
    assert not (tmp_path / "bad" / "params.json").exists()


def test_run_many_starts_a_run_on_the_first_free_worker_once_the_run_it_needs_has_ended(tmp_path, monkeypatch):
    """./study table4's order: a pile starts as soon as its stream has ended and been kept (`ended`), while a
    long run still holds the other worker; a run whose prerequisite failed never starts; each run gets the
    YADE threads asked for."""
    from runs import launch
    events, lock = [], threading.Lock()

    def fake_run_one(doc, out, limits=None, root=None, threads=1):
        with lock:
            events.append(("start", doc["n"], threads))
        time.sleep(doc["s"])
        with lock:
            events.append(("end", doc["n"]))
        return doc["code"]
    monkeypatch.setattr(launch, "run_one", fake_run_one)
    spec = lambda n, s, code=0: {"n": n, "s": s, "code": code, "physics_hash": "h"}
    docs = {n: spec(n, *v) for n, v in {"long": (1.5,), "stream": (0.2,), "pile": (0.1,), "bad": (0.1, 3),
                                         "orphan": (0.1,)}.items()}
    kept = lambda n, code: events.append(("kept", n))
    codes = launch.run_many(docs, tmp_path, None, None, jobs=2, log=lambda m: None,
                            after={"pile": "stream", "orphan": "bad"}, ended=kept, threads=2)
    assert codes == {"long": 0, "stream": 0, "pile": 0, "bad": 3, "orphan": launch.NOT_STARTED}
    assert {e[2] for e in events if e[0] == "start"} == {2}
    at = {e[:2]: k for k, e in enumerate(events)}
    assert at[("end", "stream")] < at[("kept", "stream")] < at[("start", "pile")] < at[("end", "long")]
    assert ("start", "orphan") not in at
