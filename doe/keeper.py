"""Runs kept in the repository as they finish, so that a study whose runs span many machines (each
session ends, with all it started, after a few hours) resumes on a new one.

A Keeper serves one folder: before a step runs, every run folder not yet done gets the committed run of
the same rig, parameters and physics hash (doe.committed.reuse); while the step runs, a thread commits
every finished run every POLL_S (doe.committed.commit), and once more when the step ends or is
interrupted. The sequential chain keeps its runs in layout.kept_dir ([profiles.P.sequential]
keep_runs), the two-fidelity campaign in its campaign folder, ./study table4 its pile runs (with the
latest checkpoint of each unfinished one) in reference/table4/.

With ./run_all.sh's wall log (results/<profile>/logs/wall.log), each new commit merges that log into the
folder's wall.log and adds '<invocation> <epoch s> kept <run>' for the invocation running now (the one
of its last 'start' line): the wall time of an invocation killed at a session's end counts up to its
last kept run (postproc.report_data.wall_seconds reads both logs).
"""
import contextlib
import shlex
import threading
import time
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from core import layout
from core.config import Config
from core.versions import git_commit
from doe import committed
from runs import folder

POLL_S = 15.0         # [s] between commits while a step runs
Run = tuple[Path, dict[str, Any]]     # (run folder, its params.json doc: core.params.child_input)


def command_text(how: str, doc: dict[str, Any]) -> str:
    """command.txt of a kept run of params.json `doc`: the project commit, the command `how` that made it
    and the ./study run-one that makes the same run alone (its explicit parameters)."""
    explicit = doc["explicit"]
    sets = "".join(f" --set {shlex.quote(f'{k}={v}')}" for k, v in explicit.items() if k not in ("profile", "shape", "out"))
    return (f"# made at project commit {git_commit()} by (from the project folder):\n{how}\n"
            f"# the same run alone:\n./study run-one {doc['rig']} --profile {explicit['profile']} "
            f"--shape {explicit['shape']}{sets} --out reference-scratch/{doc['run_id']}\n")


def job_runs(cfg: Config, jobs: Sequence[Any]) -> list[Run]:
    """[(run folder, params.json doc)] of runs.runners.Job rows."""
    return [(j.run_dir, j.doc(cfg)) for j in jobs]


def merge_logs(source: Path, dest: Path, extra: str = "") -> None:
    """dest = the lines of dest and source, each once, in time order (then `extra`); atomic."""
    lines = {ln for p in (source, dest) if p.is_file() for ln in p.read_text().splitlines() if ln.strip()}
    ordered = sorted(lines, key=lambda ln: float(ln.split()[1]))
    tmp = dest.with_name(f".{dest.name}.partial")
    tmp.write_text("".join(f"{ln}\n" for ln in ordered) + extra)
    tmp.replace(dest)


def current_invocation(wall_log: Path) -> str | None:
    """The invocation of the last 'start' line of a wall log, or None."""
    starts = [ln.split()[0] for ln in wall_log.read_text().splitlines() if ln.split()[2:3] == ["start"]] \
        if wall_log.is_file() else []
    return starts[-1] if starts else None


class Keeper:
    """The runs of a study kept in `dest` (module doc); `how`: the command that makes them (command.txt)."""

    def __init__(self, cfg: Config, dest: str | Path, how: str, wall_log: Path | None = None,
                 log: Callable[[str], Any] = print):
        self.cfg, self.dest, self.how, self.wall_log, self.log = cfg, Path(dest), how, wall_log, log
        self._lock = threading.Lock()

    def commit(self, runs: Sequence[Run]) -> list[Path]:
        """Commit every run of `runs` that finished with its physics and is not kept yet, and the latest
        checkpoint of each unfinished one (committed.commit_checkpoint); returns the finished ones new."""
        new = []
        with self._lock:
            for run_dir, doc in runs:
                if folder.current(run_dir, doc["physics_hash"]) and not committed.is_kept(run_dir, self.dest):
                    new.append(committed.commit(self.cfg, run_dir, self.dest, command_text(self.how, doc)))
                elif committed.commit_checkpoint(self.cfg, run_dir, self.dest, command_text(self.how, doc)):
                    self.log(f"[keep] {Path(run_dir).name}: its latest checkpoint kept in {self.dest}")
            if new and self.wall_log is not None:
                self._mark(self.wall_log, new)
        return new

    def _mark(self, wall_log: Path, new: list[Path]) -> None:
        invocation = current_invocation(wall_log)
        now = int(time.time())
        extra = "".join(f"{invocation} {now} kept {p.name}\n" for p in new) if invocation else ""
        self.dest.mkdir(parents=True, exist_ok=True)
        merge_logs(wall_log, self.dest / layout.WALL_LOG, extra)
        if extra:
            with open(wall_log, "a") as f:
                f.write(extra)

    @contextlib.contextmanager
    def keeping(self, runs: Sequence[Run]) -> Iterator[int]:
        """Reuse the committed runs (yields how many), commit those finished but not kept yet (an invocation
        killed before it kept them), then commit `runs` as they finish until the block ends."""
        reused = committed.reuse(self.cfg, runs, self.dest, self.log)
        self.commit(runs)
        stop = threading.Event()

        def watch() -> None:
            while not stop.wait(POLL_S):
                self.commit(runs)
        watcher = threading.Thread(target=watch, daemon=True)
        watcher.start()
        try:
            yield reused
        finally:
            stop.set()
            watcher.join()
            self.commit(runs)
