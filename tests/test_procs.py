"""runs.procs: no child process group outlives its runner (no YADE: `sh -c 'sleep 300; true'` stands
in for yade-batch, the sleep for the YADE job it spawns)."""
import json
import signal
import subprocess
import time
from pathlib import Path

from runs import procs

ROOT = Path(__file__).resolve().parents[1]
CHILD = ["sh", "-c", "sleep 300; true"]          # a child (sh) with a grandchild (sleep) in its group
RUNNER = """
import sys
sys.path.insert(0, sys.argv[1])
from runs import procs
root, guard = sys.argv[2], sys.argv[3] == "guard"

def run():
    proc = procs.start(%r, root, root + "/child.log", root=root, run_dir=root + "/runs/r1", token="t1")
    print(proc.pid, flush=True)
    procs.wait(proc)

if guard:
    with procs.Children(root):
        run()
else:
    run()
""" % CHILD


def group(pgid):
    """Running (non-zombie) pids of process group `pgid`, read from /proc."""
    pids = []
    for p in Path("/proc").iterdir():
        try:
            fields = (p / "stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            pids.append(int(p.name))
    return sorted(pids)


def until(test, timeout=5.0):
    """Wait until test() is true (asserts it became true within `timeout` s)."""
    deadline = time.monotonic() + timeout
    while not test():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def fake_runner(root, guard):
    """A runner process with one child group (sh + sleep) running; returns (runner Popen, child pid)."""
    runner = subprocess.Popen(["/usr/bin/python3", "-c", RUNNER, str(ROOT), str(root), "guard" if guard else "bare"],
                              stdout=subprocess.PIPE, text=True,      # SIGINT as in a terminal, even under a
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))   # background pytest
    child = int(runner.stdout.readline())
    until(lambda: len(group(child)) == 2)        # sh and its sleep
    return runner, child


def registry(root):
    return json.loads((root / procs.REGISTRY).read_text())


def test_sigkilled_runner_leaves_a_group_the_next_runner_ends(tmp_path):
    runner, child = fake_runner(tmp_path, guard=False)
    entry, = registry(tmp_path)
    assert (entry["pid"], entry["pgid"], entry["token"]) == (child, child, "t1")
    assert entry["run_dir"] == f"{tmp_path}/runs/r1" and isinstance(entry["started"], float)
    assert entry["cmd"] == "sh -c 'sleep 300; true'" and entry["runner"] == runner.pid
    runner.kill()
    runner.wait()
    until(lambda: child not in group(child))     # PR_SET_PDEATHSIG: the direct child dies with the runner ...
    orphans = group(child)
    assert len(orphans) == 1                     # ... but not the grandchild: it keeps running
    assert [e["pid"] for e in procs.leftovers(tmp_path)] == [child]
    lines = []
    assert [e["pid"] for e in procs.end_leftovers(tmp_path, lines.append)] == [child]
    assert group(child) == []
    assert len(lines) == 1 and all(s in lines[0] for s in (str(child), "sleep 300", "runs/r1"))
    assert registry(tmp_path) == [] and procs.leftovers(tmp_path) == []


def test_sigint_and_sigterm_end_the_runners_groups(tmp_path):
    for sig, code in ((signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGINT, -signal.SIGINT)):
        runner, child = fake_runner(tmp_path, guard=True)
        runner.send_signal(sig)
        assert runner.wait(timeout=10) == code   # SIGINT: KeyboardInterrupt, Python then exits by SIGINT
        assert group(child) == []
        assert registry(tmp_path) == []


def test_wait_times_out_and_ends_the_group(tmp_path):
    proc = procs.start(CHILD, tmp_path, tmp_path / "log.txt", root=tmp_path, run_dir=tmp_path, token="t")
    until(lambda: len(group(proc.pid)) == 2)
    t0 = time.monotonic()
    assert procs.wait(proc, timeout=0.2) == procs.EXIT_TIMEOUT
    assert time.monotonic() - t0 < procs.GRACE_S and group(proc.pid) == [] and registry(tmp_path) == []


def test_wait_ends_what_a_finished_child_left_behind(tmp_path):
    proc = procs.start(["sh", "-c", "sleep 300 & echo started"], tmp_path, tmp_path / "log.txt")
    assert procs.wait(proc) == 0
    assert group(proc.pid) == [] and (tmp_path / "log.txt").read_text() == "started\n"


def test_kill_group_of_a_gone_group_is_harmless(tmp_path):
    proc = procs.start(["true"], tmp_path, tmp_path / "log.txt")
    proc.wait()
    t0 = time.monotonic()
    procs.kill_group(proc.pid)
    assert time.monotonic() - t0 < 1.0
    procs.wait(proc)


POOL_RUNNER = """
import sys
sys.path.insert(0, sys.argv[1])
from runs import launch, procs
root = sys.argv[2]

def fake_run_one(doc, out, limits=None, root_=None, threads=1):  # stands in for a YADE run: one child group
    proc = procs.start(%r, root, root + "/child.log", root=root)
    print("started", doc["n"], proc.pid, flush=True)
    return procs.wait(proc)

launch.run_one = fake_run_one
docs = {f"r{k}": {"n": k, "physics_hash": "h"} for k in range(4)}
with procs.Children(root):
    launch.run_many(docs, root + "/runs", None, root, jobs=1, log=lambda m: None)
""" % CHILD


def test_a_stop_signal_during_run_many_starts_no_further_run(tmp_path):
    """SIGTERM while the first of four queued runs is in flight: that run's group is ended, the
    runner exits 143 and none of the three queued runs starts (the pool used to go on with them)."""
    runner = subprocess.Popen(["/usr/bin/python3", "-c", POOL_RUNNER, str(ROOT), str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    first = runner.stdout.readline().split()
    assert first[:2] == ["started", "0"]
    child = int(first[2])
    until(lambda: len(group(child)) == 2)
    runner.send_signal(signal.SIGTERM)
    out, _ = runner.communicate(timeout=20)
    assert runner.returncode == 128 + signal.SIGTERM
    assert "started" not in out, out
    assert group(child) == [] and registry(tmp_path) == []
