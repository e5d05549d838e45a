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
from test_reliability import N_RUNS, pids_under, results, small_study, start_run, wait_for, yade_jobs

STALL_S = 60.0                 # [s]: healthy runs went > 20 s without a beat at load 20 on 2 cores
STALL = ("stall_timeout_s = 300.0", f"stall_timeout_s = {STALL_S}")     # [runner]; the shipped value is minutes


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


def beating(jobs, patience=60.0):
    """The first of the YADE jobs `jobs()` ({pid: run folder}) whose run has a heartbeat (one started
    up), else after `patience` [s] the first one: (pid, run folder)."""
    deadline = time.time() + patience
    while True:
        found = jobs()
        ready = [(p, r) for p, r in found.items() if (r / "heartbeat").is_file()]
        if ready or (found and time.time() > deadline):
            return (ready or list(found.items()))[0]
        assert time.time() < deadline + 600, "no YADE job started"
        time.sleep(0.2)


def stop_a_child(root, stopped):
    """SIGSTOP a YADE job of `root` that has started up (beating); returns (its pid, its run folder)."""
    pid, run = beating(lambda: yade_jobs(root))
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
    assert "KILLED by the runner: no heartbeat" in (run / "log.attempt1.txt").read_text()   # kept, with why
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
    assert run_sh(tmp_path, "sleep 1; touch heartbeat; sleep 60", Limits(None, 1.0)) == EXIT_STALLED  # a beat, then none
    assert time.monotonic() - t0 < 10
    assert "KILLED by the runner: no heartbeat for" in (tmp_path / "log.txt").read_text()
    assert f"[runner] {tmp_path} ended: no heartbeat" in capsys.readouterr().out
    beats = "for i in 1 2 3 4 5 6 7 8; do touch heartbeat; sleep 0.5; done"     # 4 s, beats every 0.5 s
    assert run_sh(tmp_path, beats, Limits(None, 1.5)) == 0
    (tmp_path / "heartbeat").unlink()                 # (runs.folder.prepare removes it before each attempt)
    t0 = time.monotonic()
    assert run_sh(tmp_path, "sleep 3; touch heartbeat; sleep 0.5", Limits(None, 1.0, startup_s=5.0)) == 0
    assert run_sh(tmp_path, "sleep 60", Limits(None, 1.0, startup_s=2.0)) == EXIT_STALLED   # never beats
    assert "no heartbeat since its start" in (tmp_path / "log.txt").read_text() and time.monotonic() - t0 < 20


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
        pid, _ = beating(lambda: {p: out for p in pids_under(out, "yade")})
        os.kill(pid, signal.SIGSTOP)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 125 and "ended: no heartbeat" in stdout and "FAILED (exit 125" in stderr, stderr
    assert not pids_under(out)

