"""The process table of this machine, read from /proc (Linux)."""
import os
from pathlib import Path
from typing import Iterable, Mapping

Stat = tuple[str, int, int]    # (state, process group, start time [clock ticks after boot]) of a process


def stat(pid: int | str) -> Stat | None:
    """(state, process group, start time [clock ticks after boot]) of `pid`, None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            text = f.read()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()     # after "pid (comm) ": state, ppid, pgrp, ... starttime
    return fields[0], int(fields[2]), int(fields[19])


def parent(pid: int) -> int | None:
    """The parent pid of `pid`, None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return int(text[text.rindex(")") + 2:].split()[1])


def processes() -> dict[int, Stat]:
    """{pid: stat(pid)} of every process."""
    table = {int(n): stat(n) for n in os.listdir("/proc") if n.isdigit()}
    return {pid: s for pid, s in table.items() if s}


def boot_id() -> str:
    """Identity of this boot of this machine (pids and start ticks mean nothing in another)."""
    return Path("/proc/sys/kernel/random/boot_id").read_text().strip()


def live_groups(pgids: Iterable[int], table: Mapping[int, Stat] | None = None) -> set[int]:
    """The groups among `pgids` with a running (non-zombie) member."""
    table = processes() if table is None else table
    return {s[1] for s in table.values() if s[0] != "Z"} & set(pgids)


def started(ticks: int) -> float:
    """[epoch s] of a process start time in clock ticks after boot (stat()[2])."""
    for line in Path("/proc/stat").read_text().splitlines():
        if line.startswith("btime "):
            return float(line.split()[1]) + ticks / os.sysconf("SC_CLK_TCK")
    raise OSError("/proc/stat: no btime line")


def environ(pid: int, name: str) -> str | None:
    """The value of environment variable `name` of process `pid`, None if unset or unreadable."""
    try:
        items = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    except OSError:
        return None
    key = name.encode() + b"="
    return next((i[len(key):].decode(errors="replace") for i in items if i.startswith(key)), None)
