"""The one way the study starts YADE: a run folder prepared by the parent (params.json),
then `yade` (one run) or `yade-batch` (a table of runs) as a child process in its own
process group, owned by this process (runs.procs)."""
import os
import shlex
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from core import names
from core.config import ROOT
from runs import folder, procs
from runs.watch import Limits, note as watch_note, say as watch_say
from runs.progress import eta_text
from runs.tables import write_table

SCRIPTS = ROOT / "yade_scripts"
POLL_S = 2.0                  # [s] between progress calls while a child runs
NOT_STARTED = 126             # run_many's code for a run whose prerequisite failed
Watch = Callable[[Any], tuple[int, str] | None]   # watch(proc): (exit code, reason) to end the child, else None


class RunFailed(RuntimeError):
    """A run a study step needs did not finish; the message names its log."""


def yade_command(script: str, *args: Any, threads: int = 1) -> list[str]:
    """Command line of a YADE script (yade_scripts/<script>.py): no GUI, `threads` OpenMP threads (YADE's -j)."""
    return ["yade", f"-j{threads}", "-n", "-x", str(SCRIPTS / f"{script}.py"), *map(str, args)]


def yade_batch_command(table: str | Path, script: str, jobs: int, logs: str | Path) -> list[str]:
    """yade-batch over `table` with `jobs` parallel one-thread runs; per-run logs at `logs` ('@' = run name).
    yade-batch pastes the table and script paths unquoted into each job's shell command: the script
    goes in quoted, the table must be a path without spaces (relative to the working directory)."""
    if any(c.isspace() for c in str(table)):
        raise ValueError(f"yade-batch table path with a space: {table}")
    return ["yade-batch", "-j", str(jobs), "--job-threads", "1", "--log", str(logs), "--disable-pynotify",
            str(table), shlex.quote(str(SCRIPTS / f"{script}.py"))]


def child_env(table: str | Path | None = None, line: int | None = None, threads: int = 1) -> dict[str, str]:
    """Environment of a YADE child: the project importable, `threads` OpenMP threads, the table row to read."""
    env = dict(os.environ, OMP_NUM_THREADS=str(threads),
               PYTHONPATH=os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    if table is not None:
        env["YADE_BATCH"] = f"{table}:{line}"
    return env


def start(cmd: Sequence[Any], cwd: str | Path, log_path: str | Path, root: str | Path | None,
          env: Mapping[str, str] | None = None, limits: Limits | None = None, run_dir: str | Path | None = None,
          poll: Callable[[], Any] | None = None, watch: Watch | None = None) -> int:
    """Run `cmd` in its own process group with output appended to `log_path`, listed under the
    results folder `root` while it runs (runs.procs); `poll()` is called every POLL_S while it runs.
    The runner's own clock (runs.watch): `watch(proc)`, called every POLL_S, returns (exit code,
    reason) to end the child; by default Limits `limits` on the run writing into `run_dir` (exit
    124 over run_timeout_s, 125 for a stale heartbeat), the reason printed and appended to the log.
    Returns the exit code. Whatever it started is ended when it exits, is ended or this process
    is interrupted."""
    proc = procs.start(cmd, cwd, log_path, env=env or child_env(), root=root, run_dir=run_dir)
    started = time.time()
    if watch is None and limits is not None:
        overdue = limits.overdue

        def watch(_: Any) -> tuple[int, str] | None:
            return overdue(run_dir, started)
    try:
        while proc.poll() is None:
            if poll is not None:
                poll()
            ended = watch(proc) if watch is not None else None
            if ended:
                procs.wait(proc, 0)
                watch_note(log_path, ended[1])
                watch_say(f"[runner] {run_dir or ' '.join(map(str, cmd[:1]))} ended: {ended[1]}")
                return ended[0]
            time.sleep(POLL_S)
    except BaseException:
        procs.wait(proc, 0)
        raise
    return procs.wait(proc)


def run_yade(script: str, table: str | Path, line: int, cwd: str | Path, run_dir: str | Path, root: str | Path | None,
             limits: Limits | None = None, threads: int = 1) -> int:
    """yade_scripts/<script>.py on row `line` of `table` (its `out` = `run_dir`) under runs.watch.Limits
    `limits`, on `threads` threads; returns the exit code."""
    return start(yade_command(script, threads=threads), cwd, Path(run_dir) / names.LOG, root,
                 child_env(table, line, threads), limits, run_dir=run_dir)


def run_one(doc: Mapping[str, Any], out: str | Path, limits: Limits | None = None,
            root: str | Path | None = None, threads: int = 1) -> int:
    """Write `out`/params.json of the resolved run `doc` (core.params.child_input), then run its
    script there under runs.watch.Limits `limits` (no run_s for a doc without a wall limit,
    core.params.wall_limit); returns the exit code. Old results in `out` are
    removed before YADE starts; `root`: the results folder whose registry lists the child (default
    `out`). The table names the folder as "." (YADE runs in it), so any path fits a table cell. `threads`:
    YADE's OpenMP threads for this one run (lower wall time, not CPU: docs/performance.md)."""
    out = Path(out).resolve()
    if limits is not None and doc.get("timeout_s", limits.run_s) is None:       # a run without a wall limit
        limits = replace(limits, run_s=None)
    folder.prepare(out, doc)
    table = write_table(out / "run.table", [{"description": "run", "out": "."}])
    return run_yade(doc["script"], table, 2, out, out, root or out, limits, threads)


def run_many(docs: Mapping[str, Mapping[str, Any]], base: str | Path, limits: Limits | None, root: str | Path | None,
             jobs: int = 1, label: str = "run", log: Callable[[str], Any] = print,
             after: Mapping[str, str] | None = None, ended: Callable[[str, int], Any] | None = None,
             threads: int = 1) -> dict[str, int]:
    """Run the resolved runs `docs` ({name: child_input doc}) into `base`/<name>, `jobs` at a time in the
    given order (each under runs.watch.Limits `limits`, on `threads` of YADE's threads), skipping those
    finished with the same physics; returns {name: exit code}. Progress: runs done / total, elapsed and ETA.
    `after` ({run: the run it needs}): a run whose prerequisite is to run starts on the first free
    worker once that one has ended with exit 0 (and `ended` has been called for it), never before;
    if the prerequisite failed it is not started (exit NOT_STARTED). `ended(name, code)` is called as
    each run ends (e.g. doe.keeper.Keeper.commit of it, so that what it made is kept before a run
    that reads it starts)."""
    base, t0 = Path(base), time.monotonic()
    todo = [n for n, doc in docs.items() if not folder.current(base / n, doc["physics_hash"])]
    codes = {n: 0 for n in docs if n not in todo}
    needs = {n: p for n, p in (after or {}).items() if n in todo and p in todo}
    log(f"[{label}] {len(docs)} runs, {len(codes)} done already, {len(todo)} to run on {jobs} worker{'s' * (jobs != 1)}"
        + "".join(f"; {n} after {p}" for n, p in needs.items()))
    pool, running = ThreadPoolExecutor(max_workers=jobs), {}
    start_run = lambda n: running.update({pool.submit(run_one, docs[n], base / n, limits, root, threads): n})
    try:
        for n in todo:
            if n not in needs:
                start_run(n)
        while running:
            for future in wait(running, return_when=FIRST_COMPLETED)[0]:
                name = running.pop(future)
                codes[name] = future.result()
                if ended is not None:
                    ended(name, codes[name])
                log(f"[{label}] {len(codes)}/{len(docs)} {name}: {'ok' if codes[name] == 0 else f'FAILED (exit {codes[name]})'}"
                    f"; {eta_text(time.monotonic() - t0, len(codes) - len(docs) + len(todo), len(todo), jobs)}")
                for n in [n for n, p in needs.items() if p == name]:
                    del needs[n]
                    if codes[name] == 0:
                        start_run(n)
                    else:
                        codes[n] = NOT_STARTED
                        log(f"[{label}] {len(codes)}/{len(docs)} {n}: not started, {name} failed")
    except BaseException:      # interrupted (a signal's KeyboardInterrupt or SystemExit): queued runs never start
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return codes
