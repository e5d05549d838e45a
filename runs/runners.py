"""Run the design: one interface, two engines.

* LocalRunner: yade-batch on this machine, one thread per job, -j cores.
* DaskRunner: a Dask distributed client; each task runs one YADE simulation as
  a subprocess in its run folder (a LocalCluster when no scheduler is given).

Shared rules: the shared fills (batch/fills, doe.fill = "shared") run first.
Before YADE starts, the parent resolves each table row and writes the run's
params.json (runs.folder.prepare). A run that finished (runs.folder.finished)
with the physics hash its row gives now is skipped; any other run is (re)run. A
crashed, timed-out, stalled or NaN run is retried `retries` times with its log
kept (log.attempt<k>.txt), then reported as failed: never counted. Both runners
keep their own clock on each run (runs.watch: runner.run_timeout_s and
runner.stall_timeout_s, from outside the YADE child). Ctrl-C loses only the runs
in flight; the next `./study run` picks up where it stopped.
"""
import errno
import os
import socket
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence, TextIO

from core import layout, names
from core.config import Config
from core.names import TESTS
from core.params import NOT_COMPARED
from core.schema import ConfigError
from runs import folder, launch
from runs.progress import eta_text
from runs.watch import WHY, BatchWatch, Limits, say
from core.params import child_input
from runs.tables import read_table, write_table

CONNECT_S = 10.0              # [s] a Dask scheduler has to answer


@dataclass
class Job:
    """One table row: the run it describes and where it lives."""
    test: str
    table: Path
    line: int
    row: dict
    root: Path
    _doc: dict | None = field(default=None, repr=False, compare=False)

    @property
    def name(self) -> str:
        return self.row["description"]

    @property
    def run_dir(self) -> Path:
        return self.root / self.row["out"]

    @property
    def explicit(self) -> dict[str, Any]:
        """The row's parameters (without its name and folder)."""
        return {k: v for k, v in self.row.items() if k != "description" and k not in NOT_COMPARED}

    @property
    def is_fill(self) -> bool:
        """A shared fill (save_fill = 1), made before the runs that start from it."""
        return bool(self.row.get("save_fill"))

    @property
    def fill_file(self) -> Path | None:
        """The saved fill this run starts from, or None."""
        return self.root / self.row["fill_file"] if self.row.get("fill_file") else None

    def doc(self, cfg: Config) -> dict[str, Any]:
        """params.json content of this run (core.params.child_input), resolved once."""
        if self._doc is None:
            self._doc = child_input(cfg, self.test, self.explicit, self.name)
        return self._doc


def load_jobs(root: str | Path) -> list[Job]:
    """Every row of every table in root/batch/fills and root/batch, fills first (a malformed row
    raises ValueError naming file:line)."""
    jobs = []
    batch = Path(root) / layout.BATCH
    for table in sorted((batch / layout.FILLS).glob("*_s*.table")) + sorted(batch.glob("*_s*.table")):
        test = table.name.split("_s")[0]
        if test not in TESTS:
            raise ValueError(f"{table}: table name must start with one of {TESTS}")
        for line, row in read_table(table):
            missing = {"description", "out", "shape", "profile"} - set(row)
            if missing:
                raise ValueError(f"{table}:{line}: missing columns {sorted(missing)}")
            jobs.append(Job(test, table, line, row, Path(root)))
    return jobs


def check_rows(cfg: Config, jobs: Sequence[Job]) -> None:
    """Resolve every row before anything is deleted or started: ConfigError naming the table,
    line and column of the first bad value."""
    for j in jobs:
        try:
            j.doc(cfg)
        except ConfigError as e:
            raise ConfigError(f"{j.table}:{j.line}: column {e.key}", e.value, e.allowed) from None


def is_done(job: Job, cfg: Config) -> bool:
    """The run finished with the physics its row and the current config give."""
    return folder.current(job.run_dir, job.doc(cfg)["physics_hash"])


def reuse_finished(cfg: Config, jobs: Sequence[Job], pool: str | Path, out: TextIO = sys.stdout) -> int:
    """Copy into the folders of the jobs not yet done the finished runs of the same input
    (runs.folder.input_key: same rig, parameters, seed, profile and physics) found in the run
    folders under `pool` (./study calibrate looks in results/<profile>/runs, ./study run in
    results/<profile>/calibrate/runs: the calibration's round 0 is the profile's own design when
    their sizes agree); returns how many."""
    todo = [j for j in jobs if not is_done(j, cfg)]
    pool = Path(pool)
    if not todo or not pool.is_dir():
        return 0
    found: dict[str, Path] = {}
    for run in sorted(pool.iterdir()):
        params = folder.read(run, names.PARAMS)
        if isinstance(params, dict) and folder.finished(run):
            found.setdefault(folder.input_key(params), run)
    reused = 0
    for j in todo:
        source = found.get(folder.input_key(j.doc(cfg)))
        if source:
            folder.adopt(j.run_dir, source, j.name)
            reused += 1
    if reused:
        out.write(f"[run] {reused} runs copied from {pool}: the same input, already finished there\n")
    return reused


def state(job: Job, cfg: Config) -> str:
    """Why a run does not count: 'not run', 'failed' or 'stale' (runs.folder.state)."""
    return folder.state(job.run_dir, job.doc(cfg)["physics_hash"])


def prepare(job: Job, cfg: Config, attempt: int) -> None:
    """Fresh run folder with its params.json (runs.folder.prepare)."""
    folder.prepare(job.run_dir, job.doc(cfg), attempt)


def run_job(test: str, table: str | Path, line: int, root: str | Path, run_dir: str | Path,
            limits: Limits | None) -> tuple[str, int]:
    """Run one table row with YADE under runs.watch.Limits `limits` (used by Dask workers); returns
    (run name, exit code). A run already finished (its task rescheduled after its worker died
    just after) is not run again."""
    if folder.finished(run_dir):
        return Path(run_dir).name, 0
    return Path(run_dir).name, launch.run_yade(test, table, line, root, run_dir, root, limits)


class Progress:
    """Prints runs done / failed / total, elapsed time and ETA."""

    def __init__(self, total: int, stream: TextIO = sys.stdout, label: str = "run", workers: int = 1) -> None:
        self.total, self.t0, self.stream, self.label, self.workers = total, time.time(), stream, label, workers
        self.last: tuple[int, int] | None = None

    def show(self, done: int, failed: int) -> None:
        if (done, failed) == self.last:
            return
        self.last = (done, failed)
        eta = eta_text(time.time() - self.t0, done, self.total - failed, self.workers)
        self.stream.write(f"[{self.label}] {done}/{self.total} done, {failed} failed, {eta}\n")
        self.stream.flush()


def batches(jobs: Sequence[Job]) -> list[list[Job]]:
    """Jobs grouped for one yade-batch table each: same test, same columns, same run folder parent."""
    groups: dict[tuple[str, tuple[str, ...], str], list[Job]] = {}
    for j in jobs:
        groups.setdefault((j.test, tuple(sorted(j.row)), str(Path(j.row["out"]).parent)), []).append(j)
    return list(groups.values())


class LocalRunner:
    """yade-batch on this machine (one combined pending table per test and column set), watched by
    runs.watch.BatchWatch under Limits `limits`: yade-batch has no per-job timeout of its own."""

    def __init__(self, jobs: int | None = None, limits: Limits | None = None) -> None:
        self.jobs_n, self.limits = jobs or os.cpu_count() or 1, limits

    def run(self, jobs: Sequence[Job], progress: Callable[[Sequence[Job]], Any]) -> None:
        for k, batch in enumerate(batches(jobs)):
            test, root = batch[0].test, batch[0].root
            table = write_table(root / layout.BATCH / f"pending_{test}_{k}.table", [j.row for j in batch])
            logs = Path(batch[0].row["out"]).parent / "@" / names.LOG     # out = <folder>/<description>
            cmd = launch.yade_batch_command(table.relative_to(root), test, self.jobs_n, logs)
            log = root / layout.BATCH / f"yade-batch_{test}_{k}.log"
            log.unlink(missing_ok=True)
            watch = BatchWatch(batch, table, log, self.limits or Limits())
            launch.start(cmd, root, log, root, poll=lambda: progress(batch), watch=watch)
            progress(batch)


class DaskRunner:
    """Dask distributed: a LocalCluster, or an existing scheduler at `scheduler` (tcp://host:8786),
    which must answer at once (OSError naming it otherwise). Each worker keeps runs.watch.Limits
    `limits` on the run it started."""

    def __init__(self, jobs: int | None = None, limits: Limits | None = None, scheduler: str | None = None) -> None:
        self.jobs_n, self.limits, self.scheduler = jobs or os.cpu_count() or 1, limits, scheduler
        if scheduler:
            reachable(scheduler)

    def run(self, jobs: Sequence[Job], progress: Callable[[Sequence[Job]], Any]) -> None:
        from distributed import Client, LocalCluster, as_completed
        cluster = None if self.scheduler else LocalCluster(n_workers=self.jobs_n, threads_per_worker=1,
                                                            processes=True, dashboard_address=None)
        try:
            client = Client(self.scheduler or cluster, timeout=CONNECT_S)
        except OSError as e:
            raise OSError(errno.EHOSTUNREACH, f"Dask scheduler does not answer ({e})", self.scheduler) from None
        try:
            futures = [client.submit(run_job, j.test, str(j.table), j.line, str(j.root), str(j.run_dir),
                                     self.limits, key=f"{j.name}-{time.time_ns()}", pure=False) for j in jobs]
            for done in as_completed(futures):
                if done.status == "finished" and done.result()[1] in WHY:
                    name, rc = done.result()
                    say(f"[runner] {name} ended by its worker (exit {rc}: {WHY[rc]}); it counts as failed "
                        "(retried while retries are left)")
                progress(jobs)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


Runner = LocalRunner | DaskRunner      # what run_design runs a stage's jobs with


def reachable(address: str, timeout_s: float = CONNECT_S) -> None:
    """ConfigError unless `address` is a Dask scheduler address (tcp://host:port); OSError naming it
    unless something listens there within `timeout_s` [s]."""
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port
    try:
        scheme, location = parse_address(address)
        host, port = parse_host_port(location)
    except (ValueError, TypeError):
        raise ConfigError("--scheduler", address, "a Dask scheduler address, e.g. tcp://host:8786") from None
    if scheme != "tcp":
        raise ConfigError("--scheduler", address, "a tcp:// Dask scheduler address, e.g. tcp://host:8786")
    try:
        socket.create_connection((host, port), timeout_s).close()
    except OSError as e:
        raise OSError(e.errno or errno.EHOSTUNREACH, f"Dask scheduler does not answer ({e.strerror or e})",
                      address) from None


def run_design(cfg: Config, jobs: Sequence[Job], runner: Runner, retries: int,
               out: TextIO = sys.stdout) -> list[Job]:
    """Run every job not yet done, the shared fills first, retrying failures; returns the jobs
    that still failed (a run whose fill failed is not started and is among them)."""
    fills = [j for j in jobs if j.is_fill]
    failed = run_stage(cfg, fills, runner, retries, out, "fill") if fills else []
    lost = {j.run_dir / names.FILL_NPZ for j in failed}
    runs = [j for j in jobs if not j.is_fill]
    blocked = [j for j in runs if j.fill_file in lost]
    if blocked:
        out.write(f"[run] {len(blocked)} runs not started: their fill failed\n")
    return failed + blocked + run_stage(cfg, [j for j in runs if j not in blocked], runner, retries, out, "run")


def run_stage(cfg: Config, jobs: Sequence[Job], runner: Runner, retries: int, out: TextIO,
              label: str) -> list[Job]:
    """Run the `jobs` not yet done, retrying failures; returns the jobs that still failed."""
    pending = [j for j in jobs if not is_done(j, cfg)]
    what = "runs in the design" if label == "run" else "shared fills"
    out.write(f"[{label}] {len(jobs)} {what}, {len(jobs) - len(pending)} already done, {len(pending)} to run\n")
    bar = Progress(len(pending), out, label, runner.jobs_n)
    finished: set[str] = set()
    for attempt in range(retries + 1):
        if not pending:
            break
        if attempt:
            out.write(f"[{label}] retry {attempt}/{retries}: {', '.join(j.name for j in pending)}\n")
        for j in pending:
            prepare(j, cfg, attempt)

        def progress(batch: Sequence[Job]) -> None:
            finished.update(j.name for j in batch if is_done(j, cfg))
            bar.show(len(finished), 0)

        runner.run(pending, progress)
        pending = [j for j in pending if not is_done(j, cfg)]
        finished.difference_update(j.name for j in pending)     # a run seen done whose folder went since
        bar.show(len(finished), len(pending))
    return pending
