"""Runs that cannot be lost, doubled or mis-read (smoke profile, a small design): kills of the
runner's own PID, a study lock, validated results and tables, safe output folders, a physics
hash of values only, run_all.sh resume and interruption, and random kills then a resume."""
import json
import os
import random
import resource
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import ROOT, study

SMALL = (("shapes = [1, 2]\ndoe_points = 3", "shapes = [1]\ndoe_points = 2"), ("replicates = 3", "replicates = 1"),
         ('calibration = "sequential"      # ./run_all.sh', 'calibration = "lhs"      # ./run_all.sh'))   # the design chain
N_RUNS = 6                                   # 2 tests x (2 points + 1 replicate)


def small_study(tmp_path, config_copy, *replacements):
    """(env, results root) of a designed small smoke study."""
    env = {"STUDY_CONFIG": str(config_copy(*SMALL, *replacements)), "STUDY_RESULTS": str(tmp_path / "results")}
    assert study("design", "--profile", "smoke", env=env).returncode == 0
    return env, tmp_path / "results" / "smoke"


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished small smoke study (design, run, collect) to copy from."""
    base = tmp_path_factory.mktemp("finished")
    cfg = base / "config"
    shutil.copytree(ROOT / "config", cfg)
    text = (cfg / "study.toml").read_text()
    for old, new in SMALL:
        text = text.replace(old, new, 1)
    (cfg / "study.toml").write_text(text)
    env = {"STUDY_CONFIG": str(cfg / "study.toml"), "STUDY_RESULTS": str(base / "results")}
    for step in ("design", "run", "collect"):
        p = study(step, "--profile", "smoke", env=env)
        assert p.returncode == 0, p.stdout + p.stderr
    return env, base / "results" / "smoke"


def copy_of(finished, tmp_path):
    env, root = finished
    shutil.copytree(root.parent, tmp_path / "results")
    return dict(env, STUDY_RESULTS=str(tmp_path / "results")), tmp_path / "results" / "smoke"


def results(root):
    """{run_id: mtime} of the result.json files."""
    return {p.parent.name: p.stat().st_mtime for p in root.glob("runs/*/result.json")}


def pids_under(root, command=""):
    """PIDs of live processes whose command line or working directory is under `root` (and whose command line
    holds `command`), each read once: a process that ends while it is read is not counted."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if (d / "stat").read_text().rsplit(")", 1)[1].split()[0] == "Z":
                continue
            cwd, cmd = os.readlink(d / "cwd"), (d / "cmdline").read_bytes().decode(errors="replace")
        except OSError:
            continue
        if (cwd.startswith(str(root)) or str(root) in cmd) and command in cmd:
            found.append(int(d.name))
    return found


def default_sigint():
    """preexec_fn: SIGINT handled as in a terminal, even when pytest itself was started in the background
    (a non-interactive shell starts background jobs with SIGINT ignored, and children inherit that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_run(env, *extra):
    return subprocess.Popen([str(ROOT / "study"), "run", "--profile", "smoke", "--jobs", "1", *extra],
                            env=dict(os.environ, **env), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, preexec_fn=default_sigint)


def wait_for(cond, timeout=600):
    deadline = time.time() + timeout
    while not cond():
        assert time.time() < deadline, "timed out"
        time.sleep(0.2)


def yade_running(root):
    return bool(pids_under(root, "yade"))


def yade_jobs(root):
    """{pid: run folder} of the YADE processes yade-batch runs for `root` (a job's stdout is its run's log)."""
    found = {}
    for pid in pids_under(root):
        try:
            env, cmd = (Path(f"/proc/{pid}/{f}").read_bytes() for f in ("environ", "cmdline"))
            log = Path(os.readlink(f"/proc/{pid}/fd/1"))
        except OSError:
            continue
        if b"YADE_BATCH=" in env and b"yade-batch" not in cmd and log.name == "log.txt":
            found[pid] = log.parent
    return found


def test_sigkill_of_the_runner_alone_leaves_nothing_running_and_the_next_run_completes(tmp_path, config_copy):
    env, root = small_study(tmp_path, config_copy)
    proc = start_run(env)
    wait_for(lambda: results(root) and yade_running(root))
    os.kill(proc.pid, signal.SIGKILL)                        # the runner's own PID, not its group
    proc.wait()
    before = results(root)
    again = study("run", "--profile", "smoke", env=env)
    assert again.returncode == 0, again.stdout + again.stderr
    assert f"{len(before)} already done" in again.stdout
    assert len(results(root)) == N_RUNS and not pids_under(root)
    for name, mtime in before.items():
        assert results(root)[name] == mtime                  # finished runs kept, not redone


def test_sigint_to_the_runner_stops_its_yade_and_the_run_is_not_counted(tmp_path, config_copy):
    env, root = small_study(tmp_path, config_copy)
    proc = start_run(env)
    wait_for(lambda: yade_running(root))
    os.kill(proc.pid, signal.SIGINT)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "interrupted" in out
    at_stop = results(root)
    time.sleep(3.0)
    assert not pids_under(root) and results(root) == at_stop    # its YADE did not go on to write a result
    p = study("run", "--profile", "smoke", env=env)
    assert p.returncode == 0 and f"{len(at_stop)} already done, {N_RUNS - len(at_stop)} to run" in p.stdout


def test_a_second_runner_on_the_same_results_refuses(tmp_path, config_copy):
    env, root = small_study(tmp_path, config_copy)
    first = start_run(env)
    wait_for(lambda: (root / ".runner" / "lock.json").is_file())
    second = study("run", "--profile", "smoke", env=env)
    holder = json.loads((root / ".runner" / "lock.json").read_text())
    assert second.returncode == 2 and f"PID {first.pid}" in second.stderr and holder["started"] in second.stderr
    first.wait(timeout=900)
    assert first.returncode == 0 and len(results(root)) == N_RUNS


@pytest.mark.parametrize("key", ["aor_deg", "cpu_s"])
def test_a_string_in_a_result_is_a_failed_run_named_with_path_and_key(finished, tmp_path, key):
    env, root = copy_of(finished, tmp_path)
    res = root / "runs" / "bucket_s1_p01" / "result.json"
    data = json.loads(res.read_text())
    data[key] = "abc"
    res.write_text(json.dumps(data))
    p = study("collect", "--profile", "smoke", env=env)
    assert p.returncode == 1 and str(res) in p.stderr and f"{key} = 'abc'" in p.stderr
    assert "Traceback" not in p.stderr
    p = study("run", "--profile", "smoke", env=env)           # re-run, then counted
    assert p.returncode == 0 and f"{N_RUNS - 1} already done, 1 to run" in p.stdout


def test_a_table_that_lost_a_column_stops_the_run_and_deletes_nothing(finished, tmp_path):
    env, root = copy_of(finished, tmp_path)
    table = root / "batch" / "bucket_s1.table"
    rows = [ln.split() for ln in table.read_text().splitlines()]
    k = rows[0].index("cc_stat")
    table.write_text("\n".join(" ".join(c for i, c in enumerate(r) if i != k) for r in rows) + "\n")
    before = results(root)
    p = study("run", "--profile", "smoke", env=env)
    assert p.returncode == 2 and "bucket_s1.table:2: column cc_stat" in p.stderr and "missing" in p.stderr
    assert results(root) == before


def test_a_bad_value_in_a_row_stops_the_run_before_yade(finished, tmp_path):
    env, root = copy_of(finished, tmp_path)
    table = root / "batch" / "anchor_s1.table"
    lines = table.read_text().splitlines()
    head = lines[0].split()
    cells = lines[2].split()
    cells[head.index("cc_stat")] = "1.5"
    lines[2] = " ".join(cells)
    table.write_text("\n".join(lines) + "\n")
    before = results(root)
    p = study("run", "--profile", "smoke", env=env)
    assert p.returncode == 2 and "anchor_s1.table:3: column cc_stat" in p.stderr and "[0, 1]" in p.stderr
    assert results(root) == before and "Traceback" not in p.stderr


@pytest.mark.parametrize("where", ["/", "home", "project", "foreign"])
def test_out_refuses_unsafe_folders(tmp_path, where):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "result.json").write_text("{}")
    out = {"/": "/", "home": str(Path.home()), "project": str(ROOT), "foreign": str(foreign)}[where]
    p = study("run-one", "drop", "--out", out)
    assert p.returncode == 2 and "--out" in p.stderr
    assert not (Path(out) / "log.txt").exists() or where == "project"
    assert (foreign / "result.json").read_text() == "{}"


def test_report_only_edits_keep_finished_runs(finished, tmp_path):
    env, root = copy_of(finished, tmp_path)
    path = Path(env["STUDY_CONFIG"])
    text = path.read_text().replace("restitution_measured = 0.25", "restitution_measured = 0.3", 1)
    path.write_text(text.replace('source = "T2 (calibrated); measured e', 'source = "T2 (edited); measured e', 1))
    p = study("run", "--profile", "smoke", env=env)
    assert p.returncode == 0 and f"{N_RUNS} already done, 0 to run" in p.stdout


def run_all(env, timeout=1800):
    return subprocess.run([str(ROOT / "run_all.sh"), "--profile", "smoke", "--jobs", "1"], cwd=ROOT,
                          env=dict(os.environ, **env), capture_output=True, text=True, timeout=timeout)


def test_run_all_reruns_a_moved_run_and_passes_an_interruption_on(finished, tmp_path):
    env, root = copy_of(finished, tmp_path)
    shutil.move(root / "runs" / "anchor_s1_p02", tmp_path / "moved")
    proc = subprocess.Popen([str(ROOT / "run_all.sh"), "--profile", "smoke", "--jobs", "1"], cwd=ROOT,
                            env=dict(os.environ, **env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, preexec_fn=default_sigint)
    wait_for(lambda: yade_running(root))
    os.killpg(proc.pid, signal.SIGINT)                       # Ctrl-C: SIGINT to the whole foreground group
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 130 and "interrupted" in out
    done = run_all(env)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert (root / "runs" / "anchor_s1_p02" / "result.json").is_file()
    assert len(pd.read_csv(root / "runs.csv")) == N_RUNS


def mount_tmpfs(where, size="8m"):
    """A small tmpfs at `where`; the mount error text when mounting is not allowed here (not root), else None."""
    where.mkdir(parents=True, exist_ok=True)
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], capture_output=True,
                       text=True)
    return p.stderr.strip() or "mount failed" if p.returncode else None


def unmount(where):
    """Kill what still runs under `where` (a failed test's leftovers), then unmount it."""
    for pid in pids_under(where):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    subprocess.run(["umount", "-l", str(where)], check=True)


def fill(disk):
    """Fill the file system of `disk` up: a filler file written until ENOSPC; returns its path."""
    path = disk / "filler"
    fd = os.open(path, os.O_CREAT | os.O_WRONLY)
    try:
        while True:
            os.write(fd, b"\0" * 65536)
    except OSError:
        pass
    finally:
        os.close(fd)
    return path


def ours(pid, runner):
    """Process `pid` descends from process `runner`."""
    while pid > 1:
        try:
            pid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except OSError:
            return False
        if pid == runner:
            return True
    return False


def stopped_child_ended(root, proc, timeout):
    """SIGSTOP a YADE process of the runner `proc`; True once it is gone within `timeout` [s] (the runner
    ended it: no heartbeat), False when it was not; when the runner had no child to stop, whether the
    runner has ended (its runs all done)."""
    wait_for(lambda: proc.poll() is not None or any(ours(p, proc.pid) for p in yade_jobs(root)), 300)
    deadline = time.time() + 60                      # one that has started up (its first heartbeat written)
    while time.time() < deadline and proc.poll() is None and not any(
            (run / "heartbeat").is_file() for p, run in yade_jobs(root).items() if ours(p, proc.pid)):
        time.sleep(0.2)
    jobs = {p: run for p, run in yade_jobs(root).items() if ours(p, proc.pid)}     # not a dead runner's leftover
    pids = sorted(jobs, key=lambda p: not (jobs[p] / "heartbeat").is_file())
    if not pids:
        return proc.poll() is not None
    os.kill(pids[0], signal.SIGSTOP)
    deadline = time.time() + timeout
    while time.time() < deadline and pids[0] in pids_under(root):     # (a zombie is gone)
        time.sleep(0.5)
    if pids[0] not in pids_under(root):
        return True
    os.kill(pids[0], signal.SIGKILL)                 # a test that failed leaves nothing stopped
    return False


def test_random_kills_then_resume(tmp_path, config_copy):
    """Kill the runner (SIGKILL or SIGINT, its own PID), stop one of its YADE children (SIGSTOP: ended
    after runner.stall_timeout_s) and fill its results disk up (a small tmpfs, else `ulimit -f 0` of the
    runner: it ends with one line, no traceback), in random order at random times, then let it finish:
    every run counted once, each by the process started for it, nothing left running."""
    disk = tmp_path / "disk"
    no_mount = mount_tmpfs(disk)
    try:
        env, root = small_study(disk, config_copy, ("stall_timeout_s = 300.0", "stall_timeout_s = 60.0"))
        rng = random.Random(7)
        kinds = [signal.SIGKILL, signal.SIGINT, signal.SIGSTOP, "full disk"]
        rng.shuffle(kinds)
        for kind in kinds:
            proc = start_run(env)
            time.sleep(rng.uniform(2.0, 15.0))
            if kind == signal.SIGSTOP:
                assert stopped_child_ended(root, proc, 300), "a stopped YADE child was not ended"   # start-up: 120 s
                if proc.poll() is None:                  # (its retry may have finished the study)
                    os.kill(proc.pid, signal.SIGINT)
            elif kind == "full disk":
                if no_mount:
                    os.prlimit(proc.pid, resource.RLIMIT_FSIZE, (0, 0))     # ulimit -f 0: no file may grow
                else:
                    filler = fill(disk)
                out, _ = proc.communicate(timeout=600)
                assert proc.returncode in (0, 1) and "Traceback" not in out, out
                if not no_mount:
                    filler.unlink()
            else:
                os.kill(proc.pid, kind)
            proc.wait(timeout=120)
        p = study("run", "--profile", "smoke", env=env)
        assert p.returncode == 0, p.stdout + p.stderr
        assert study("collect", "--profile", "smoke", env=env).returncode == 0
        runs = pd.read_csv(root / "runs.csv")
        assert len(runs) == N_RUNS and runs.run_id.is_unique
        for run in root.glob("runs/*"):
            params, result = (json.loads((run / f).read_text()) for f in ("params.json", "result.json"))
            assert result["run_token"] == params["run_token"]
            assert (run / "log.txt").read_text().count("RESULT {") == 1     # one process wrote this run folder
        assert not list((root / ".runner").glob("*.tmp"))
        time.sleep(1.0)
        assert not pids_under(root)
    finally:
        if not no_mount:
            unmount(disk)
