"""Outputs a later step reads are complete or not replaced: a file is written aside and renamed
over the old one, a step's folder of several files is written aside whole and swapped in
(swap_dir), and sha256 names what a derived file was made from (core.provenance)."""
import ctypes
import errno
import hashlib
import os
import shutil
from pathlib import Path
from typing import Any

_AT_FDCWD, _RENAME_EXCHANGE = -100, 2          # linux/fcntl.h, linux/fs.h


def write_text(path: str | Path, text: str) -> Path:
    """Write `text` to `path` via a file of this process beside it and a rename: a reader sees the
    old file or the new one, never a part (a crash leaves at most the .tmp-<pid> file)."""
    path = Path(path)
    tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_csv(path: str | Path, frame: Any) -> Path:
    """DataFrame `frame` to the CSV file `path` (no index), atomically as write_text."""
    return write_text(path, frame.to_csv(index=False))


def sha256(path: Path) -> str | None:
    """Hex sha256 of a file's bytes, None when it is absent."""
    path = Path(path)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def text_sha256(text: str) -> str:
    """Hex sha256 of `text` as write_text stores it (UTF-8): the sha256 of that file."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def pid_alive(pid: int) -> bool:
    """Whether process `pid` runs on this host (one of another user counts as running)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def aside(target: str | Path) -> Path:
    """A new empty folder <target>.tmp-<pid> beside `target` to write a step's files into (swap_dir
    then puts it in place); folders left so by dead processes are removed first."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    for old in target.parent.glob(f"{target.name}.tmp-*"):
        pid = old.name.rsplit("-", 1)[-1]
        if pid.isdigit() and (int(pid) == os.getpid() or not pid_alive(int(pid))):
            shutil.rmtree(old, ignore_errors=True)
    new = target.with_name(f"{target.name}.tmp-{os.getpid()}")
    new.mkdir()
    return new


def _exchange(a: str | Path, b: str | Path) -> bool:
    """Swap two paths in one step (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    fn = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if fn is None:
        return False
    if fn(_AT_FDCWD, os.fsencode(str(a)), _AT_FDCWD, os.fsencode(str(b)), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def swap_dir(new: str | Path, target: str | Path) -> Path:
    """Put the folder `new` (aside()) in place of `target` and remove the old one. Readers see the
    old folder or the new one: one atomic exchange where the filesystem has it, else the old one is
    renamed to <target>.old-<pid> first and restore() brings it back after a crash in between."""
    new, target = Path(new), Path(target)
    if not target.exists():
        os.rename(new, target)
        return target
    if not _exchange(new, target):
        old = target.with_name(f"{target.name}.old-{os.getpid()}")
        os.rename(target, old)
        os.rename(new, target)
        new = old
    shutil.rmtree(new, ignore_errors=True)
    return target


def restore(target: str | Path) -> Path:
    """Bring back a folder that a swap_dir interrupted between its two renames left at .old-<pid>."""
    target = Path(target)
    olds = sorted(target.parent.glob(f"{target.name}.old-*")) if target.parent.is_dir() else []
    if olds and not target.exists():
        os.rename(olds[-1], target)
    return target
