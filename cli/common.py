"""What the command modules share: the option helpers, the checks of their inputs, the results
folder's lock and the runner of --backend."""
import contextlib
import os
import shlex
import sys
from pathlib import Path

from core.schema import ConfigError

EXIT_BAD_INPUT = 2


def backend_options(s):
    """--backend, --jobs, --scheduler of a command that runs a design."""
    s.add_argument("--backend", default="local", choices=("local", "dask"))
    jobs_option(s, "parallel runs (default: cores; Dask: local workers)")
    s.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 (default: a LocalCluster)")


def jobs_option(s, help="parallel runs (default: cores)"):
    s.add_argument("--jobs", type=int, help=help)


def threads_option(s, help="YADE's OpenMP threads per run (default 1): lower wall time, not CPU"):
    s.add_argument("--threads", type=int, default=1, help=help)


def check_threads(args):
    """ConfigError unless --threads is in [1, this machine's cores]."""
    cores = os.cpu_count() or 1
    if not 1 <= args.threads <= cores:
        raise ConfigError("--threads", args.threads, f"an integer in [1, {cores}] (this machine's cores)")


def shape_option(s, default=2, help=None):
    s.add_argument("--shape", type=int, default=default, help=help or f"kernel shape (default {default})")


def seeds_option(s, default, help):
    s.add_argument("--seeds", type=int, nargs="+", default=default, help=help)


def sets_option(s):
    s.add_argument("--set", action="append", metavar="KEY=VALUE", help="override one parameter (repeatable)")


def rpm_option(s, help="speed [rpm] (repeatable; default: the validation's)"):
    s.add_argument("--rpm", type=float, action="append", help=help)


def failed_runs(label, codes, logs):
    """Print the runs of {name: exit code} `codes` that failed (their logs under `logs`) and return True if any did."""
    failed = [n for n, c in codes.items() if c != 0]
    if failed:
        print(f"[{label}] FAILED: {', '.join(failed)} (logs in {logs})", file=sys.stderr)
    return bool(failed)


def command_line():
    """The ./study command line this process runs (for a kept run's command.txt)."""
    return "./study " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else "./study"


def keeper(study, shape):
    """The doe.keeper.Keeper of the profile's kept runs (layout.kept_dir), or None when it keeps none."""
    from core import layout
    from doe.keeper import Keeper
    kept = layout.kept_dir(study.config, study.profile, shape)
    return Keeper(study.config, kept, command_line(), study.paths.wall_log, lambda m: print(m, flush=True)) if kept else None


def parse_sets(items):
    """['k=v', ...] -> {k: value}; a malformed item is a bad-input error."""
    from core.params import parse_value
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError("--set", item, "key=value")
        out[key.strip()] = parse_value(value)
    return out

def load_jobs(root):
    """The runs of a results folder's tables; a malformed table is a bad-input error."""
    from runs import runners
    try:
        return runners.load_jobs(root)
    except ValueError as e:
        raise ConfigError("table", str(e), "a well-formed yade-batch table (./study design writes them)") from None

def need(path, profile, step):
    """Bad-input error unless the earlier step's output `path` exists."""
    if not path.is_file():
        raise ConfigError("--profile", profile, f"a profile with {path}: run ./study {step} first")

@contextlib.contextmanager
def owned(root, command):
    """The results folder `root` locked for `command` (a second runner refuses, naming this one), the
    leftovers of a dead runner ended, and every process started inside ended with it (runs.procs)."""
    from runs import procs
    from runs.lock import StudyLock
    Path(root).mkdir(parents=True, exist_ok=True)
    with StudyLock(root, command), procs.Children(root):
        yield

def make_runner(cfg, args):
    """The runner of --backend (local yade-batch or Dask) with --jobs workers and, for Dask, --scheduler."""
    from runs import runners
    from runs.watch import Limits
    if args.backend == "dask":
        return runners.DaskRunner(args.jobs, Limits.of(cfg), args.scheduler)
    return runners.LocalRunner(args.jobs, Limits.of(cfg))

def check_shape_and_seeds(cfg, args, seeds=True):
    """Bad-input errors for --shape (a clump template) and --seeds (2 or more, >= 0)."""
    if str(args.shape) not in cfg["clumps"]:
        raise ConfigError("--shape", args.shape, f"one of the clump templates {sorted(int(k) for k in cfg['clumps'])}")
    if seeds and (len(set(args.seeds)) < 2 or min(args.seeds) < 0):
        raise ConfigError("--seeds", args.seeds, "at least 2 different seeds >= 0 (the scatter needs them)")
