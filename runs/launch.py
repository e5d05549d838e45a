"""The one way the study starts YADE: a run folder prepared by the parent (params.json),
then `yade` (one run) or `yade-batch` (a table of runs) as a child process in its own
process group, owned by this process (runs.procs)."""
import os
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from core import names
from core.config import ROOT
from runs import folder, procs
from runs.progress import eta_text
from runs.tables import write_table

SCRIPTS = ROOT / "yade_scripts"
POLL_S = 2.0                  # [s] between progress calls while a child runs


class RunFailed(RuntimeError):
    """A run a study step needs did not finish; the message names its log."""


def yade_command(script, *args):
    """Command line of a YADE script (yade_scripts/<script>.py): no GUI, one thread."""
    return ["yade", "-j1", "-n", "-x", str(SCRIPTS / f"{script}.py"), *map(str, args)]


def yade_batch_command(table, script, jobs, logs):
    """yade-batch over `table` with `jobs` parallel one-thread runs; per-run logs at `logs` ('@' = run name)."""
    return ["yade-batch", "-j", str(jobs), "--job-threads", "1", "--log", str(logs), "--disable-pynotify",
            str(table), str(SCRIPTS / f"{script}.py")]


def child_env(table=None, line=None):
    """Environment of a YADE child: the project importable, one OpenMP thread, the table row to read."""
    env = dict(os.environ, OMP_NUM_THREADS="1",
               PYTHONPATH=os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    if table is not None:
        env["YADE_BATCH"] = f"{table}:{line}"
    return env


def start(cmd, cwd, log_path, root, env=None, timeout=None, run_dir=None, poll=None):
    """Run `cmd` in its own process group with output appended to `log_path`, listed under the
    results folder `root` while it runs (runs.procs); `poll()` is called every POLL_S while it runs.
    Returns the exit code (124: killed after `timeout` s). Whatever it started is ended when it
    exits, times out or this process is interrupted."""
    proc = procs.start(cmd, cwd, log_path, env=env or child_env(), root=root, run_dir=run_dir)
    try:
        while poll is not None and proc.poll() is None:
            poll()
            time.sleep(POLL_S)
    except BaseException:
        procs.wait(proc, 0)
        raise
    rc = procs.wait(proc, timeout)
    if rc == procs.EXIT_TIMEOUT:
        with open(log_path, "a") as log:
            log.write(f"\nKILLED: exceeded runner.run_timeout_s = {timeout} s\n")
    return rc


def run_yade(script, table, line, cwd, run_dir, root, timeout=None):
    """yade_scripts/<script>.py on row `line` of `table` (its `out` = `run_dir`); returns the exit code."""
    return start(yade_command(script), cwd, Path(run_dir) / names.LOG, root, child_env(table, line), timeout,
                 run_dir=run_dir)


def run_one(doc, out, timeout=None, root=None):
    """Write `out`/params.json of the resolved run `doc` (core.params.child_input), then run its
    script there; returns the exit code. Old results in `out` are removed before YADE starts;
    `root`: the results folder whose registry lists the child (default `out`)."""
    out = Path(out).resolve()
    folder.prepare(out, doc)
    table = write_table(out / "run.table", [{"description": out.name, "out": str(out)}])
    return run_yade(doc["script"], table, 2, out, out, root or out, timeout)


def run_many(docs, base, timeout, root, jobs=1, label="run", log=print):
    """Run the resolved runs `docs` ({name: child_input doc}) into `base`/<name>, `jobs` at a
    time in the given order, skipping those finished with the same physics; returns {name: exit
    code}. Progress: runs done / total, elapsed and ETA."""
    base, t0 = Path(base), time.monotonic()
    todo = [n for n, doc in docs.items() if not folder.current(base / n, doc["physics_hash"])]
    codes = {n: 0 for n in docs if n not in todo}
    log(f"[{label}] {len(docs)} runs, {len(codes)} done already, {len(todo)} to run on {jobs} worker{'s' * (jobs != 1)}")
    pool = ThreadPoolExecutor(max_workers=jobs)
    try:
        running = {pool.submit(run_one, docs[n], base / n, timeout, root): n for n in todo}
        for k, future in enumerate(as_completed(running), 1):
            name, elapsed = running[future], time.monotonic() - t0
            codes[name] = future.result()
            log(f"[{label}] {len(codes)}/{len(docs)} {name}: {'ok' if codes[name] == 0 else f'FAILED (exit {codes[name]})'}"
                f"; {eta_text(elapsed, k, len(todo), jobs)}")
    except BaseException:      # interrupted (a signal's KeyboardInterrupt or SystemExit): queued runs never start
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return codes
