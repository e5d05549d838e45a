"""A full disk, a read-only results folder, an unreachable scheduler: one line naming the folder or
address and exit 1, never a traceback; the stop-signal handler cannot fail on a full disk."""
import json
import signal
import socket
import subprocess
import time

import pytest

from conftest import study
from test_reliability import SMALL, fill, mount_tmpfs, pids_under, start_run, unmount, wait_for, yade_running


@pytest.fixture
def disk(tmp_path):
    """A small tmpfs at tmp_path/disk (skip where mounting is not allowed), unmounted after the test."""
    where = tmp_path / "disk"
    why = mount_tmpfs(where)
    if why:
        pytest.skip(f"cannot mount a tmpfs here ({why}): a full or read-only disk needs one (root)")
    yield where
    unmount(where)


def designed(disk, config_copy):
    env = {"STUDY_CONFIG": str(config_copy(*SMALL)), "STUDY_RESULTS": str(disk / "results")}
    assert study("design", "--profile", "smoke", env=env).returncode == 0
    return env, disk / "results" / "smoke"


def one_line(p):
    """The command failed with exit 1 and one line on stderr, no traceback."""
    return p.returncode == 1 and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_a_full_disk_is_one_line_naming_the_folder(disk, config_copy):
    env, root = designed(disk, config_copy)
    fill(disk)
    p = study("run", "--profile", "smoke", env=env)
    assert one_line(p), p.stdout + p.stderr
    assert "No space left on device" in p.stderr and str(root) in p.stderr
    assert not (root / ".runner" / "lock.json").exists()                    # no empty lock file left


def test_a_read_only_results_folder_is_one_line_naming_it(disk, config_copy):
    env, root = designed(disk, config_copy)
    subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
    for step in (["run"], ["design"], ["collect", "--allow-missing"]):
        p = study(*step, "--profile", "smoke", env=env)
        assert one_line(p), p.stdout + p.stderr
        assert "Read-only file system" in p.stderr and str(root) in p.stderr


def test_sigterm_on_a_full_disk_exits_143_and_leaves_no_entry_or_temporary_file(disk, config_copy):
    env, root = designed(disk, config_copy)
    proc = start_run(env)
    wait_for(lambda: yade_running(root), 300)
    fill(disk)
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 143, out
    registry = root / ".runner" / "children.json"
    assert not registry.exists() or json.loads(registry.read_text()) == []
    assert not list((root / ".runner").glob("*.tmp"))
    time.sleep(1.0)
    assert not pids_under(root)


def closed_port():
    """A local TCP port nothing listens on."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_unreachable_scheduler_is_one_line_naming_it(tmp_path, config_copy):
    env, root = designed(tmp_path, config_copy)
    address = f"tcp://127.0.0.1:{closed_port()}"
    t0 = time.monotonic()
    p = study("run", "--profile", "smoke", "--backend", "dask", "--scheduler", address, env=env)
    assert one_line(p) and address in p.stderr, p.stdout + p.stderr
    assert time.monotonic() - t0 < 25 and not (root / "runs").exists()


def test_a_malformed_scheduler_address_is_bad_input(tmp_path, config_copy):
    env, _ = designed(tmp_path, config_copy)
    p = study("run", "--profile", "smoke", "--backend", "dask", "--scheduler", "udp://127.0.0.1:x", env=env)
    assert p.returncode == 2 and "--scheduler" in p.stderr and "tcp://host:8786" in p.stderr, p.stderr
