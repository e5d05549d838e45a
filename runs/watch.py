"""The runner's own clock on what it started (wall time, read from outside the YADE child).

A run is ended when it has run longer than runner.run_timeout_s (exit 124), or when its
heartbeat (<run folder>/heartbeat, touched by the child every yade_scripts.scene.BEAT_S of
wall time from its scene loop) is older than runner.stall_timeout_s (exit 125): a stopped,
hung or disk-starved child, or one whose run folder was deleted. Before the first beat the
run's start counts as one, with at least STARTUP_S for YADE's start-up.

yade-batch runs its jobs in its own process group through a thread each (runs.runners.LocalRunner):
BatchWatch finds each job's YADE by the table row in its environment (YADE_BATCH), ends an
overdue one (its processes killed; yade-batch marks it failed and goes on), and ends yade-batch
itself when a job thread died (a traceback in its log) or no job has run for that long.
"""
import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

from core import names
from runs import proctable, procs
from runs.tables import read_table

if TYPE_CHECKING:
    from runs.runners import Job

EXIT_STALLED = 125            # exit code of a run ended for a heartbeat older than runner.stall_timeout_s
STARTUP_S = 120.0             # [s] at least, before a run's first heartbeat and for yade-batch between jobs
WHY = {procs.EXIT_TIMEOUT: "over runner.run_timeout_s", EXIT_STALLED: "heartbeat older than runner.stall_timeout_s"}


def say(line: str) -> None:
    """One line to the user (stdout, at once): a run was ended."""
    print(line, file=sys.stdout, flush=True)


@dataclass(frozen=True)
class Limits:
    """Wall-time limits [s] of one run: `run_s` in all, `stall_s` between heartbeats, and until the
    first heartbeat max(stall_s, startup_s) (YADE's start-up takes tens of seconds on a loaded
    machine); None: no limit (stall_s None for a child that writes no heartbeat: LIGGGHTS, the
    bare-YADE bench)."""
    run_s: float | None = None
    stall_s: float | None = None
    startup_s: float = STARTUP_S

    @classmethod
    def of(cls, cfg: Mapping[str, Any], heartbeat: bool = True) -> "Limits":
        """runner.run_timeout_s and (with `heartbeat`) runner.stall_timeout_s of the config."""
        return cls(cfg["runner"]["run_timeout_s"], cfg["runner"]["stall_timeout_s"] if heartbeat else None)

    def overdue(self, run_dir: str | Path | None, started: float, now: float | None = None) -> tuple[int, str] | None:
        """(exit code, reason) when the run writing into `run_dir` since `started` [epoch s] must be
        ended now, else None."""
        now = time.time() if now is None else now
        if self.run_s is not None and now - started > self.run_s:
            return procs.EXIT_TIMEOUT, f"running for {now - started:.0f} s, over runner.run_timeout_s = {self.run_s:g}"
        if self.stall_s is None or run_dir is None:
            return None
        beat = last_beat(run_dir)
        if beat >= started and now - beat > self.stall_s:
            return EXIT_STALLED, f"no heartbeat for {now - beat:.0f} s, over runner.stall_timeout_s = {self.stall_s:g}"
        if beat < started and now - started > max(self.stall_s, self.startup_s):
            return EXIT_STALLED, (f"no heartbeat since its start {now - started:.0f} s ago, over "
                                  f"max(runner.stall_timeout_s, {self.startup_s:g} s for YADE's start-up)")
        return None


def last_beat(run_dir: str | Path) -> float:
    """Time [epoch s] of the last heartbeat in `run_dir`, 0 when there is none."""
    try:
        return (Path(run_dir) / names.HEARTBEAT).stat().st_mtime
    except OSError:
        return 0.0


def note(log_path: str | Path, reason: str) -> None:
    """The reason a run was ended, appended to its log (skipped when the log cannot be written)."""
    try:
        with open(log_path, "a") as log:
            log.write(f"\nKILLED by the runner: {reason}\n")
    except OSError:
        pass


class BatchWatch:
    """watch(proc) of one yade-batch child (runs.launch.start) running `jobs` (runs.runners.Job, in
    the order of their rows in `table`); its own log is `log_path`."""

    def __init__(self, jobs: Sequence["Job"], table: str | Path, log_path: str | Path, limits: Limits) -> None:
        self.jobs = {str(line): j for (line, _), j in zip(read_table(table), jobs)}
        self.log_path, self.limits, self.ended, self.busy = Path(log_path), limits, set[int](), time.time()

    def running(self, pgid: int) -> dict[int, tuple[str, int]]:
        """{pid: (table line, start time [clock ticks after boot])} of the YADE job processes in
        yade-batch's process group (YADE_BATCH=<table>:<line> in their environment)."""
        table = proctable.processes()
        rows = {pid: ((proctable.environ(pid, "YADE_BATCH") or "").rpartition(":")[2], s[2])
                for pid, s in table.items() if s[1] == pgid and pid != pgid and s[0] != "Z"}
        return {pid: row for pid, row in rows.items() if row[0] in self.jobs}

    def __call__(self, proc: Any) -> tuple[int, str] | None:
        jobs = self.running(proc.pid)
        now = time.time()
        if jobs:
            self.busy = now
        for pid, (line, ticks) in jobs.items():
            job = self.jobs[line]
            ended = pid not in self.ended and self.limits.overdue(job.run_dir, proctable.started(ticks), now)
            if ended:
                self.ended.add(pid)
                self.kill(pid, proc.pid)
                note(job.run_dir / names.LOG, ended[1])
                say(f"[runner] {job.name} ended: {ended[1]}; it counts as failed (retried while retries are left)")
        if self.thread_died():
            return 1, f"a yade-batch job thread died (traceback in {self.log_path}); its runs not finished are retried"
        idle = None if self.limits.stall_s is None else max(self.limits.stall_s, self.limits.startup_s)
        if idle is not None and now - self.busy > idle:
            return 1, (f"yade-batch ran no job for {now - self.busy:.0f} s, over max(runner.stall_timeout_s, "
                       f"{self.limits.startup_s:g} s) (a dead job thread, e.g. on a full disk); its runs not finished "
                       "are retried")
        return None

    @staticmethod
    def kill(pid: int, batch_pid: int) -> None:
        """SIGKILL a job's YADE `pid` (a stopped one too) and the shell yade-batch runs it in, first (it
        would write "Killed" over the note at its own offset in the log); yade-batch marks the job failed."""
        shell = proctable.parent(pid)
        for p in ([shell] if shell is not None and shell != batch_pid else []) + [pid]:
            try:
                os.kill(p, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def thread_died(self) -> bool:
        """yade-batch's log shows a traceback: a job thread that raised leaves its job running for ever."""
        try:
            return "Traceback (most recent call last)" in self.log_path.read_text(errors="replace")
        except OSError:
            return False
