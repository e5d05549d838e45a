"""Run one YADE simulation in its own folder, the same way yade-batch runs a table row."""
import os
import subprocess
from pathlib import Path

from doe.tables import write_table
from studylib import params as P
from studylib.config import ROOT

STALE = ("result.json", "result.nan.json", "params.json")


def yade_command(script, *args):
    """Command line of a YADE script (yade_scripts/<script>.py): no GUI, one thread."""
    return ["yade", "-j1", "-n", "-x", str(ROOT / "yade_scripts" / f"{script}.py"), *map(str, args)]


def yade_env(table, line):
    """Environment for a run: the table row to read, one OpenMP thread, the config in use."""
    return dict(os.environ, YADE_BATCH=f"{table}:{line}", OMP_NUM_THREADS="1")


def run_one(cfg, rig, explicit, out, timeout=None, script=None):
    """Check the parameters, then run `rig` (or `script` with the rig's parameters) into folder `out`.

    Returns the process exit code (124 = timed out). Nothing is written when a
    parameter is bad (ConfigError is raised first). Old results in `out` are
    removed first so a failed re-run can never leave a stale result behind.
    """
    P.resolve(cfg, rig, explicit)
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for name in STALE:
        (out / name).unlink(missing_ok=True)
    table = write_table(out / "run.table", [{"description": out.name, **explicit, "out": str(out)}])
    return run_yade(script or rig, table, 2, out, out / "log.txt", timeout)


def run_yade(script, table, line, cwd, log_path, timeout=None):
    """Run yade_scripts/<script>.py on row `line` of `table` in folder `cwd`, output into `log_path`;
    returns the exit code (124: killed after `timeout` s of wall time)."""
    with open(log_path, "w") as log:
        try:
            return subprocess.run(yade_command(script), env=yade_env(table, line), cwd=cwd, stdout=log,
                                  stderr=subprocess.STDOUT, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            log.write(f"\nKILLED: exceeded runner.run_timeout_s = {timeout} s\n")
            return 124
