"""One runner per results folder: <root>/.runner/lock.json, created with O_CREAT | O_EXCL.

The lock holds {pid, command, started (ISO time), host, argv}. A lock whose holder has
ended (same host; its pid gone, a zombie, or now running another command line) is stale
and is taken over with a message; a lock of another host cannot be checked and counts as
held.
"""
import datetime
import json
import os
import socket
import time
from pathlib import Path
from typing import Any, Callable, Mapping

from core import layout
from core.atomic import pid_alive

LOCK = Path(layout.RUNNER) / layout.LOCK_JSON
READ_TRIES = 10               # an empty lock file may be being written: read it again, 0.05 s apart


class LockHeld(RuntimeError):
    """The results folder is in use by another live runner; `holder` is its lock.json content."""

    def __init__(self, root: str | Path, holder: Mapping[str, Any]) -> None:
        here = socket.gethostname()
        host = "" if holder.get("host") == here else f" on host {holder.get('host')}"
        super().__init__(f"{root} is in use by PID {holder.get('pid')}{host} ({holder.get('command')}, "
                         f"started {holder.get('started')}); wait for it or stop it")
        self.holder = holder


def _cmdline(pid: int) -> list[str] | None:
    """Command line of `pid` ([] for a zombie), None when it cannot be read."""
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")[:-1]
    except OSError:
        return None


def _alive(holder: Mapping[str, Any]) -> bool:
    """The holder of a lock is still running (on another host: assumed so)."""
    if holder.get("host") != socket.gethostname():
        return True
    pid = holder.get("pid")
    if type(pid) is not int or pid <= 0:
        return False
    if not pid_alive(pid):
        return False
    return holder.get("argv") is None or _cmdline(pid) in (None, holder["argv"])


class StudyLock:
    """`with StudyLock(root, command):` this process is the only runner on results folder `root`.

    Raises LockHeld when another live process holds it. A stale lock is taken over, with a
    line to `log`. A nested StudyLock of the same process is a no-op. Release removes the
    lock file only while it is still the one this object wrote."""

    def __init__(self, root: str | Path, command: str, log: Callable[[str], Any] = print) -> None:
        self.root, self.command, self.log = root, command, log
        self.path = Path(root) / LOCK
        self.text: str | None = None      # the lock file as written by this object, while it holds it

    def __enter__(self) -> "StudyLock":
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def acquire(self) -> None:
        mine = {"pid": os.getpid(), "command": self.command,
                "started": datetime.datetime.now().isoformat(sep=" ", timespec="seconds"),
                "host": socket.gethostname(), "argv": _cmdline(os.getpid())}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                text, holder = self._read_holder()
                if text is None:                      # removed meanwhile: try again
                    continue
                if holder and self._same_process(holder, mine):
                    return                            # nested: the outer StudyLock holds it
                if holder and _alive(holder):
                    raise LockHeld(self.root, holder) from None
                self._take_over(text, holder or {})
                continue
            text = json.dumps(mine, indent=1) + "\n"
            try:
                with os.fdopen(fd, "w") as f:
                    f.write(text)
            except OSError as e:                      # a full disk: no empty lock file left behind
                self.path.unlink(missing_ok=True)
                raise OSError(e.errno, e.strerror, str(self.path)) from None
            self.text = text
            return

    @staticmethod
    def _same_process(holder: Mapping[str, Any], mine: Mapping[str, Any]) -> bool:
        return all(holder.get(k) == mine[k] for k in ("pid", "host", "argv"))

    def _read_holder(self) -> tuple[str | None, dict[str, Any] | None]:
        """(text, holder dict or None if unreadable) of the lock file; (None, None) if it is gone."""
        for _ in range(READ_TRIES):
            try:
                text = self.path.read_text()
            except FileNotFoundError:
                return None, None
            try:
                holder = json.loads(text)
                return text, holder if isinstance(holder, dict) else None
            except ValueError:
                time.sleep(0.05)
        return text, None

    def _take_over(self, text: str, holder: Mapping[str, Any]) -> None:
        """Remove the stale lock file whose content is `text`, unless another runner replaced it
        meanwhile (then that one is put back)."""
        grave = self.path.with_name(f"lock.stale.{os.getpid()}.json")
        try:
            os.rename(self.path, grave)
        except FileNotFoundError:
            return
        if grave.read_text() != text:
            try:
                os.link(grave, self.path)
            except FileExistsError:
                pass
        else:
            what = (f"of PID {holder.get('pid')} ({holder.get('command')}, started {holder.get('started')})"
                    if holder else "(unreadable)")
            self.log(f"{self.root}: taking over a stale lock {what}: that process has ended")
        grave.unlink()

    def release(self) -> None:
        if self.text is None:
            return
        try:
            if self.path.read_text() == self.text:
                self.path.unlink()
        except FileNotFoundError:
            pass
        self.text = None
