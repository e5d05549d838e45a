"""The runner's own clock (runs.watch): a stopped, overdue or orphaned YADE run is ended from outside
the child with a message and retried or failed as usual; `./study run` never waits silently."""
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import ROOT
from test_reliability import N_RUNS, pids_under, results, small_study, start_run, wait_for

STALL_S = 20.0
STALL = ("stall_timeout_s = 300.0", f"stall_timeout_s = {STALL_S}")     # [runner]; the shipped value is minutes


def yade_jobs(root):
    """{pid: run folder} of the YADE processes yade-batch runs for `root` (a job's stdout is its run's log)."""
    found = {}
    for pid in pids_under(root):
        try:
            env = Path(f"/proc/{pid}/environ").read_bytes()
            log = Path(os.readlink(f"/proc/{pid}/fd/1"))
        except OSError:
            continue
        if b"YADE_BATCH=" in env and b"yade-batch" not in Path(f"/proc/{pid}/cmdline").read_bytes() \
                and log.name == "log.txt" and log.parent.parent == root / "runs":
            found[pid] = log.parent
    return found


def gone(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


@pytest.fixture
def runner():
    """Starts `./study run` (start_run) and, whatever the test's outcome, ends it and continues and
    kills the YADE child a test stopped."""
    started, stopped = [], []

    def start(env, *extra):
        started.append(start_run(env, *extra))
        return started[-1]
    yield start, stopped
    for pid in stopped:
        for sig in (signal.SIGCONT, signal.SIGKILL):
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
    for proc in started:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=60)


def stop_a_child(root, stopped):
    """SIGSTOP the first YADE job seen; returns its run folder."""
    wait_for(lambda: yade_jobs(root), 600)
    pid, run = next(iter(yade_jobs(root).items()))
    os.kill(pid, signal.SIGSTOP)
    stopped.append(pid)
    return pid, run


def test_a_stopped_child_is_ended_after_stall_timeout_s_and_retried(tmp_path, config_copy, runner):
    start, stopped = runner
    env, root = small_study(tmp_path, config_copy, STALL)
    proc = start(env)
    pid, run = stop_a_child(root, stopped)
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    assert f"[runner] {run.name} ended: no heartbeat for" in out and f"runner.stall_timeout_s = {STALL_S:g}" in out
    assert f"retry 1/1: {run.name}" in out and gone(pid)
    assert "KILLED by the runner: no heartbeat" in (run / "log.attempt1.txt").read_text()
    assert len(results(root)) == N_RUNS and (run / "heartbeat").is_file()


def test_a_stopped_child_is_ended_after_run_timeout_s(tmp_path, config_copy, runner):
    start, stopped = runner
    env, root = small_study(tmp_path, config_copy, ("retries = 1", "retries = 0"),
                            ("run_timeout_s = 28800.0", "run_timeout_s = 45.0"))
    proc = start(env)
    pid, run = stop_a_child(root, stopped)
    out, err = proc.communicate(timeout=600)
    assert f"[runner] {run.name} ended: running for" in out and "over runner.run_timeout_s = 45" in out
    assert proc.returncode == 1 and f"{run.name}: {run / 'log.txt'}" in out and gone(pid)   # failed, no retries


def test_a_dead_yade_batch_job_thread_is_detected_and_its_runs_retried(tmp_path, config_copy, runner):
    """A run folder deleted under a running job: the child fails, yade-batch's job thread dies on
    reading its log (FileNotFoundError), and yade-batch would wait for that job for ever."""
    start, _ = runner
    env, root = small_study(tmp_path, config_copy, STALL)
    proc = start(env)
    wait_for(lambda: yade_jobs(root), 600)
    run = next(iter(yade_jobs(root).values()))
    shutil.rmtree(run)
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    assert "[runner] yade-batch ended: a yade-batch job thread died" in out and f"{run.name}" in out.split("retry 1/1")[1]
    assert len(results(root)) == N_RUNS and not pids_under(root)


# ------------------------------------------------------------ runs.launch.start (what run-one, run_many and
# the Dask workers run through), without YADE
def run_sh(tmp_path, script, limits):
    from runs import launch
    return launch.start(["sh", "-c", script], tmp_path, tmp_path / "log.txt", tmp_path, limits=limits,
                        run_dir=tmp_path)


def test_start_ends_a_silent_child_and_spares_a_beating_one(tmp_path, capsys):
    from runs.watch import EXIT_STALLED, Limits
    t0 = time.monotonic()
    assert run_sh(tmp_path, "sleep 60", Limits(None, 1.0)) == EXIT_STALLED
    assert time.monotonic() - t0 < 10
    assert "KILLED by the runner: no heartbeat for" in (tmp_path / "log.txt").read_text()
    assert f"[runner] {tmp_path} ended: no heartbeat" in capsys.readouterr().out
    beating = "for i in 1 2 3 4 5 6 7 8; do touch heartbeat; sleep 0.5; done"     # 4 s, beats every 0.5 s
    assert run_sh(tmp_path, beating, Limits(None, 1.5)) == 0


def test_start_ends_a_stopped_child_after_the_run_timeout(tmp_path):
    from runs import procs
    from runs.watch import Limits
    t0 = time.monotonic()
    code = run_sh(tmp_path, "kill -STOP $$; sleep 60", Limits(1.0, None))
    assert code == procs.EXIT_TIMEOUT and time.monotonic() - t0 < procs.GRACE_S
    assert "over runner.run_timeout_s = 1" in (tmp_path / "log.txt").read_text()


def test_run_one_keeps_the_stall_rule(tmp_path, config_copy):
    """./study run-one through runs.launch.run_one: a stopped bucket run is ended after stall_timeout_s."""
    env = dict(os.environ, STUDY_CONFIG=str(config_copy(STALL)))
    out = tmp_path / "bucket"
    proc = subprocess.Popen([str(ROOT / "study"), "run-one", "bucket", "--profile", "smoke", "--out", str(out)],
                            env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: [p for p in pids_under(out) if b"yade" in Path(f"/proc/{p}/cmdline").read_bytes()], 120)
        pid = next(p for p in pids_under(out) if b"yade" in Path(f"/proc/{p}/cmdline").read_bytes())
        os.kill(pid, signal.SIGSTOP)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 125 and "ended: no heartbeat" in stdout and "FAILED (exit 125" in stderr, stderr
    assert not pids_under(out)

