"""runs.lock: one runner per results folder; a dead runner's lock is taken over, a live one's never."""
import json
import re
import socket
import subprocess
from pathlib import Path

import pytest

from runs.lock import LOCK, LockHeld, StudyLock

ROOT = Path(__file__).resolve().parents[1]
HOLDER = """
import sys
sys.path.insert(0, sys.argv[1])
from runs.lock import StudyLock
with StudyLock(sys.argv[2], "./study run"):
    print("held", flush=True)
    sys.stdin.read()
"""


def dead_pid():
    """The pid of a process that has ended."""
    p = subprocess.Popen(["true"])
    p.wait()
    return p.pid


def write_lock(root, **fields):
    holder = {"pid": dead_pid(), "command": "./study run", "started": "2026-01-02 03:04:05",
              "host": socket.gethostname(), "argv": ["/usr/bin/python3", "./study", "run"], **fields}
    (root / LOCK).parent.mkdir(parents=True, exist_ok=True)
    (root / LOCK).write_text(json.dumps(holder))
    return holder


def test_a_live_holder_in_another_process_refuses_the_lock(tmp_path):
    holder = subprocess.Popen(["/usr/bin/python3", "-c", HOLDER, str(ROOT), str(tmp_path)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        started = json.loads((tmp_path / LOCK).read_text())["started"]
        assert re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d", started)
        with pytest.raises(LockHeld) as e:
            StudyLock(tmp_path, "./study collect").acquire()
        assert str(e.value) == (f"{tmp_path} is in use by PID {holder.pid} (./study run, started {started}); "
                                "wait for it or stop it")
    finally:
        holder.communicate("")
    assert holder.returncode == 0 and not (tmp_path / LOCK).exists()    # released on exit


def test_a_stale_lock_is_taken_over_with_a_message(tmp_path):
    stale = write_lock(tmp_path)
    lines = []
    with StudyLock(tmp_path, "./study run", log=lines.append):
        assert json.loads((tmp_path / LOCK).read_text())["command"] == "./study run"
    assert lines == [f"{tmp_path}: taking over a stale lock of PID {stale['pid']} (./study run, "
                     "started 2026-01-02 03:04:05): that process has ended"]
    assert not (tmp_path / LOCK).exists() and list((tmp_path / LOCK).parent.iterdir()) == []


@pytest.mark.parametrize("fields, stale", [({"pid": 1, "argv": ["not", "pid 1"]}, True),       # pid reused
                                           ({"host": "elsewhere"}, False),                  # cannot be checked
                                           ({"pid": 1, "argv": None}, False)])              # old lock: pid alone
def test_the_holder_is_judged_by_pid_command_line_and_host(tmp_path, fields, stale):
    write_lock(tmp_path, **fields)
    lock = StudyLock(tmp_path, "./study run", log=lambda line: None)
    if stale:
        lock.acquire()
        lock.release()
    else:
        with pytest.raises(LockHeld, match="is in use by PID"):
            lock.acquire()


def test_an_unreadable_lock_file_is_stale(tmp_path):
    (tmp_path / LOCK).parent.mkdir(parents=True)
    (tmp_path / LOCK).write_text("")              # a runner died between creating and writing it
    lines = []
    with StudyLock(tmp_path, "./study run", log=lines.append):
        pass
    assert lines == [f"{tmp_path}: taking over a stale lock (unreadable): that process has ended"]


def test_release_removes_only_our_own_lock(tmp_path):
    lock = StudyLock(tmp_path, "./study run")
    lock.acquire()
    other = write_lock(tmp_path, started="2026-05-05 05:05:05")        # replaced behind our back
    lock.release()
    assert json.loads((tmp_path / LOCK).read_text()) == other


def test_a_nested_lock_of_the_same_process_is_ours(tmp_path):
    with StudyLock(tmp_path, "./study run"):
        with StudyLock(tmp_path, "./study run-one"):
            pass
        assert (tmp_path / LOCK).exists()           # the inner one does not remove the outer's lock
    assert not (tmp_path / LOCK).exists()
