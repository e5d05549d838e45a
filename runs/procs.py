"""Child processes of a study runner, so that none outlives it (Linux: /proc, prctl).

Every child (`yade`, or `yade-batch`, which runs its YADE jobs through os.system, so in
yade-batch's process group) leads a new session, hence a process group of its own: one
killpg reaches the child and all it spawned. While it runs, it is listed in
<root>/.runner/children.json (one entry per group, see register).

- SIGINT, SIGTERM, SIGHUP and the end of the runner end its groups (Children,
  install_signal_handlers, atexit; wait ends what a child left in its group).
- SIGKILL of the runner cannot be caught: the kernel kills the direct child
  (PR_SET_PDEATHSIG), and the next runner ends the rest of the listed groups
  (end_leftovers): yade-batch's YADE jobs are not direct children.

A process that leaves its group (setsid, setpgid) escapes all this; YADE and
yade-batch do not.
"""
import atexit
import ctypes
import json
import os
import shlex
import signal
import subprocess
import threading
import time
from functools import partial
from pathlib import Path
from types import FrameType
from typing import Any, Callable, Iterable, Mapping, Sequence, cast

from core import layout
from runs.proctable import Stat, boot_id as _boot, live_groups as _live_groups, processes as _processes, stat as _stat

EXIT_TIMEOUT = 124            # exit code of a child killed for running out of time
GRACE_S = 5.0                 # [s] from SIGTERM to SIGKILL
REGISTRY = Path(layout.RUNNER) / layout.CHILDREN_JSON
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
PR_SET_PDEATHSIG = 1

_prctl = ctypes.CDLL(None, use_errno=True).prctl     # looked up here: the forked child only calls it
_prctl.argtypes = [ctypes.c_int] + [ctypes.c_ulong] * 4
_lock = threading.RLock()     # guards _ours and the registry file of this process
_ours: dict[int, tuple[Any, Any]] = {}   # pid -> (Popen, results folder or None): started here, not yet waited for
_previous: dict[int, Any] = {}   # signal -> handler replaced by install_signal_handlers
_stopping = threading.Event() # set by a stop signal: no new child starts (a pool thread would start the next run)
os.register_at_fork(after_in_child=_ours.clear)     # a forked copy of the runner owns no children


# ------------------------------------------------------------ /proc
def _group_live(entry: Mapping[str, Any], table: Mapping[int, Stat]) -> bool:
    """The group of registry `entry` still has running members (a leader pid now held by another
    process means the group is gone: Linux does not reuse a pid while its group exists)."""
    leader = table.get(entry["pgid"])
    return (leader is None or leader[2] == entry["ticks"]) and bool(_live_groups([entry["pgid"]], table))


# ------------------------------------------------------------ ending groups
def _signal_groups(pgids: Iterable[int], sig: int) -> None:
    for g in pgids:
        try:
            os.killpg(g, sig)
        except (ProcessLookupError, PermissionError):
            pass


def _end(pgids: Iterable[int], grace_s: float = GRACE_S) -> None:
    """SIGTERM (then SIGCONT, so that a stopped process gets it) to the groups `pgids`, SIGKILL after
    `grace_s` to those still running; returns once all are gone (at most 2 s after the SIGKILL)."""
    pgids = _live_groups(pgids)
    for sig, patience in ((signal.SIGTERM, grace_s), (signal.SIGKILL, 2.0)):
        if not pgids:
            return
        _signal_groups(pgids, sig)
        _signal_groups(pgids, signal.SIGCONT)
        deadline = time.monotonic() + patience
        while pgids and time.monotonic() < deadline:
            time.sleep(0.05)
            pgids = _live_groups(pgids)


def kill_group(pgid: int, grace_s: float = GRACE_S) -> None:
    """End process group `pgid`: SIGTERM to all its members, SIGKILL after `grace_s` [s];
    nothing happens for a group that is already gone."""
    _end([pgid], grace_s)


# ------------------------------------------------------------ registry <root>/.runner/children.json
def _read(root: str | Path) -> Any:
    try:
        return json.loads((Path(root) / REGISTRY).read_text())
    except (OSError, ValueError):
        return []


def _update(root: str | Path, change: Callable[[Any], list[dict[str, Any]]]) -> None:
    """Replace the registry of `root` by change(entries), atomically (tmp + os.replace). On a full
    disk the copy is removed and the registry deleted (no entries left) or rewritten in place (a
    shorter text needs no new blocks); OSError only when an entry could not be added."""
    path = Path(root) / REGISTRY
    with _lock:
        entries = change(_read(root))
        text = json.dumps(entries, indent=1) + "\n"
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        try:
            tmp.write_text(text)
            os.replace(tmp, path)
        except OSError:
            tmp.unlink(missing_ok=True)
            if not entries:
                path.unlink(missing_ok=True)
                return
            with open(path, "r+") as f:
                if len(text) > os.fstat(f.fileno()).st_size:
                    raise
                f.write(text)
                f.truncate()


def register(root: str | Path, proc: "subprocess.Popen[bytes]", run_dir: str | Path | None,
             token: str | None) -> None:
    """List child `proc` under results folder `root`: {pid, pgid, cmd, run_dir, started [epoch s],
    token, ticks (its start time), runner (this pid), runner_ticks, boot}."""
    try:
        pgid = os.getpgid(proc.pid)
    except ProcessLookupError:
        pgid = proc.pid
    child = _stat(proc.pid)
    args = proc.args if isinstance(proc.args, str) else shlex.join(map(str, cast(Sequence[Any], proc.args)))
    entry = {"pid": proc.pid, "pgid": pgid, "cmd": args, "run_dir": None if run_dir is None else str(run_dir),
             "started": time.time(), "token": token, "ticks": child and child[2], "runner": os.getpid(),
             "runner_ticks": _own_ticks(), "boot": _boot()}
    _update(root, lambda entries: [e for e in entries if e["pid"] != proc.pid] + [entry])


def unregister(root: str | Path, pid: int) -> None:
    """Drop the entry of child `pid` from the registry of `root`."""
    _update(root, lambda entries: [e for e in entries if e["pid"] != pid])


def _own_ticks() -> int:
    """The start time [clock ticks after boot] of this process (its own /proc entry is always there)."""
    own = _stat(os.getpid())
    assert own is not None
    return own[2]


def _mine(entry: Mapping[str, Any]) -> bool:
    """Registry `entry` was made by this process."""
    return (entry["runner"], entry["runner_ticks"]) == (os.getpid(), _own_ticks())


def leftovers(root: str | Path) -> list[dict[str, Any]]:
    """Registry entries of `root`, made by another process of this boot of this machine, whose
    process group still has running processes. Called at start-up under the StudyLock, these are
    what a dead runner (or its dask workers) left writing into their run folders."""
    table, boot = _processes(), _boot()
    return [e for e in _read(root) if e["boot"] == boot and not _mine(e) and _group_live(e, table)]


def end_leftovers(root: str | Path, log: Callable[[str], Any] = print,
                  grace_s: float = GRACE_S) -> list[dict[str, Any]]:
    """End the groups leftovers(root) finds, printing one line per group with `log`, and drop
    every entry not made by this process from the registry. Returns the entries ended."""
    found = leftovers(root)
    _end([e["pgid"] for e in found], grace_s)
    for e in found:
        started = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(e["started"]))
        log(f"ended process group {e['pgid']} left running by runner PID {e['runner']}: PID {e['pid']} "
            f"({e['cmd']}) in {e['run_dir']}, started {started}")
    _update(root, lambda entries: [e for e in entries if _mine(e)])
    return found


# ------------------------------------------------------------ starting and waiting
def _die_with_parent(parent: int) -> None:
    """preexec_fn: SIGKILL when the thread that started us ends, at once if it already has."""
    _prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:
        os.kill(os.getpid(), signal.SIGKILL)


def start(cmd: Sequence[Any], cwd: str | Path, log_path: str | Path, env: Mapping[str, str] | None = None,
          root: str | Path | None = None, run_dir: str | Path | None = None,
          token: str | None = None) -> "subprocess.Popen[bytes]":
    """Start `cmd` (argument list) in folder `cwd` as the leader of a new session, so of its own
    process group; stdout and stderr appended to `log_path`, stdin /dev/null. The kernel kills it
    (SIGKILL) when the *thread* that called start ends: call it from the main thread or from a
    thread that lives as long as the child. With `root`, it is listed in that results folder's
    registry (register) until wait(). Returns the Popen. After a stop signal (_on_signal) it
    raises Stopped instead: the child is started and listed under the lock the signal handler
    takes, so a child is either ended by the handler or never started."""
    with _lock:
        if _stopping.is_set():
            raise Stopped(f"not started after a stop signal: {' '.join(map(str, cmd))}")
        with open(log_path, "ab") as log:
            proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True,
                                    preexec_fn=partial(_die_with_parent, os.getpid()))
        _ours[proc.pid] = (proc, root)
    if root is not None:
        register(root, proc, run_dir, token)
    return proc


def _forget(proc: "subprocess.Popen[bytes]") -> None:
    with _lock:
        _, root = _ours.pop(proc.pid, (None, None))
    if root is not None:
        unregister(root, proc.pid)


def wait(proc: "subprocess.Popen[bytes]", timeout: float | None = None) -> int:
    """Exit code of a child from start() (EXIT_TIMEOUT = 124 when it still ran after `timeout` s).
    Whatever is still running in its group then (all of it on a timeout or an exception such as
    KeyboardInterrupt) is ended (kill_group), and the child leaves the registry."""
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        return EXIT_TIMEOUT
    finally:
        kill_group(proc.pid)
        proc.wait()
        _forget(proc)


# ------------------------------------------------------------ the guard
def end_children(grace_s: float = GRACE_S) -> None:
    """End the groups of every child this process started and has not waited for yet."""
    with _lock:
        procs = [p for p, _ in _ours.values()]
    _end([p.pid for p in procs], grace_s)
    for p in procs:
        p.poll()
        _forget(p)


class Stopped(RuntimeError):
    """A child was not started because the runner got a stop signal."""


def _on_signal(signum: int, frame: FrameType | None) -> None:
    """Refuse new children, end ours, then the handler this one replaced (SIGINT:
    KeyboardInterrupt), else SystemExit(128 + signal number). A registry that cannot be
    rewritten (a disk error) does not stop it: the next runner drops entries of ended groups."""
    with _lock:
        _stopping.set()
    try:
        end_children()
    except OSError:
        pass
    previous = _previous.get(signum)
    if callable(previous):
        previous(signum, frame)
    raise SystemExit(128 + signum)


def install_signal_handlers() -> dict[int, Any]:
    """On SIGINT, SIGTERM and SIGHUP, end our children first (main thread only; an ignored signal
    stays ignored). Returns {signal: handler replaced}, for restore_signal_handlers."""
    replaced: dict[int, Any] = {}
    _stopping.clear()
    for sig in SIGNALS:
        current = signal.getsignal(sig)
        if current not in (signal.SIG_IGN, _on_signal):
            replaced[sig] = _previous[sig] = current
            signal.signal(sig, _on_signal)
    return replaced


def restore_signal_handlers(replaced: Mapping[int, Any]) -> None:
    """Put back the handlers install_signal_handlers replaced."""
    for sig, handler in replaced.items():
        signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        _previous.pop(sig, None)


class Children:
    """`with StudyLock(root, command), Children(root):` the runner's guard over results folder
    `root`. On entering, what a dead runner left running there is ended (end_leftovers, lines to
    `log`); inside, SIGINT/SIGTERM/SIGHUP end every group this process started before they stop
    it; on leaving (normally or by an exception) the groups still running are ended and the
    signal handlers restored."""

    def __init__(self, root: str | Path, log: Callable[[str], Any] = print) -> None:
        self.root, self.log = root, log

    def __enter__(self) -> "Children":
        end_leftovers(self.root, self.log)
        self._replaced = install_signal_handlers()
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            end_children()
        finally:
            restore_signal_handlers(self._replaced)


atexit.register(end_children)
