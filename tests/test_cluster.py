"""The cluster path as a cluster runs it: a Dask scheduler and two workers, each a process of its own
on 127.0.0.1 sharing this filesystem (as nodes share one), the smoke study through `./study run
--backend dask --scheduler`, and one worker killed mid-run (its process group: a lost node). Every
run finishes exactly once (one process wrote each run folder, under its run token) and nothing the
test started is left running (docs/cluster_slurm.md shows the same commands on a SLURM cluster)."""
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import ROOT, study
from test_procs import group
from test_reliability import N_RUNS, pids_under, small_study, start_run, wait_for


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def answers(port):
    try:
        socket.create_connection(("127.0.0.1", port), 1.0).close()
        return True
    except OSError:
        return False


@pytest.fixture
def cluster(tmp_path):
    """(address, {name: worker Popen}): `dask scheduler` + 2 `dask worker` processes (one thread each),
    each leading its own session; every group is killed after the test."""
    port, logs, env = free_port(), tmp_path / "dask", dict(os.environ, PYTHONPATH=str(ROOT))
    logs.mkdir()
    started = []

    def spawn(name, *args):
        with open(logs / f"{name}.log", "w") as log:
            started.append(subprocess.Popen([sys.executable, "-m", *args], cwd=logs, env=env, stdout=log,
                                            stderr=subprocess.STDOUT, start_new_session=True))
        return started[-1]
    address = f"tcp://127.0.0.1:{port}"
    spawn("scheduler", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard")
    wait_for(lambda: answers(port), 60)
    workers = {f"w{k}": spawn(f"w{k}", "distributed.cli.dask_worker", address, "--nthreads", "1", "--nworkers", "1",
                              "--no-dashboard", "--name", f"w{k}", "--local-directory", str(logs / f"w{k}"))
               for k in range(2)}
    from distributed import Client
    with Client(address, timeout=30) as client:
        wait_for(lambda: len(client.scheduler_info()["workers"]) == 2, 120)
    yield address, workers
    for p in started:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait(timeout=30)
    wait_for(lambda: not any(group(p.pid) for p in started), 60)    # the groups' other members die after their leader


def worker_of(pid, workers):
    """The worker whose process group holds the parent of YADE process `pid`, or None."""
    try:
        ppid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
        pgid = os.getpgid(ppid)
    except (OSError, ValueError):
        return None
    return next((name for name, p in workers.items() if p.pid == pgid), None)


def test_a_study_on_a_two_worker_cluster_survives_a_lost_worker(tmp_path, config_copy, cluster):
    address, workers = cluster
    env, root = small_study(tmp_path, config_copy)
    runner = start_run(env, "--backend", "dask", "--scheduler", address)
    try:
        def busy():
            return {worker_of(p, workers) for p in pids_under(root, "yade")} - {None}
        wait_for(lambda: list(root.glob("runs/*/result.json")) and busy(), 600)
        lost = sorted(busy())[0]
        os.killpg(workers[lost].pid, signal.SIGKILL)            # the node is gone, its YADE child with it
        workers[lost].wait(timeout=30)
        out, _ = runner.communicate(timeout=900)
    finally:
        if runner.poll() is None:
            runner.kill()
    assert runner.returncode == 0, out
    assert f"[run] {N_RUNS}/{N_RUNS} done, 0 failed" in out
    for run in root.glob("runs/*"):
        params, result = (json.loads((run / f).read_text()) for f in ("params.json", "result.json"))
        assert result["run_token"] == params["run_token"]
        assert (run / "log.txt").read_text().count("RESULT {") == 1, run    # one process wrote this run folder
    assert study("collect", "--profile", "smoke", env=env).returncode == 0
    runs = pd.read_csv(root / "runs.csv")
    assert len(runs) == N_RUNS and runs.run_id.is_unique
    time.sleep(1.0)
    assert not pids_under(root)
