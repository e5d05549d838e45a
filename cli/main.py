"""./study: one command line for the whole study (`./study -h` lists the steps). Each group of
commands lives in its own module (cli.pipeline, cli.calibration, cli.side, cli.table4, cli.tools, cli.export)
and registers its subcommands here; errors and Ctrl-C are handled once, in main."""
import argparse
import os
import sys
from pathlib import Path

from cli import calibration, export, pipeline, side, table4, tools
from cli.common import EXIT_BAD_INPUT
from core import layout, names
from core.study import Study
from core.schema import ConfigError

INTERRUPTED = "the runs in flight are stopped and not counted"
GROUPS = (pipeline, calibration, side, table4, tools, export)


def build_parser():
    ap = argparse.ArgumentParser(prog="study", description=__doc__)
    ap.add_argument("--config", help="config file (default: config/study.toml or $STUDY_CONFIG)")
    ap.add_argument("--results", help="results root (default: results/ or $STUDY_RESULTS)")
    sub = ap.add_subparsers(dest="cmd", required=True)

    def command(name, help, func, profile="quick", interrupted=INTERRUPTED):
        """A subcommand running `func`, with --profile (default `profile`; None: no such option) and the
        sentence Ctrl-C prints (`interrupted`)."""
        s = sub.add_parser(name, help=help)
        if profile:
            s.add_argument("--profile", default=profile, choices=names.PROFILES)
        s.set_defaults(func=func, interrupted=interrupted)
        return s

    for group in GROUPS:
        group.add_commands(sub, command)
    return ap


def sources(args):
    """(config file or None for config/study.toml, results root) of --config / --results, else
    $STUDY_CONFIG / $STUDY_RESULTS: the only place the study reads them."""
    cfg = Path(args.config).resolve() if args.config else os.environ.get("STUDY_CONFIG") or None
    results = Path(args.results).resolve() if args.results else Path(os.environ.get("STUDY_RESULTS") or
                                                                      layout.DEFAULT_RESULTS)
    return cfg, results


def main(argv=None):
    args = build_parser().parse_args(argv)
    cfg_path, results = sources(args)
    from core.result_schema import BadResult
    from runs.launch import RunFailed
    from runs.lock import LockHeld
    try:
        layout.check_paths(results, getattr(args, "out", None))
        if getattr(args, "jobs", None) is not None and args.jobs < 1:
            raise ConfigError("--jobs", args.jobs, "an integer >= 1 (runs at a time)")
        return args.func(Study.open(cfg_path, results, getattr(args, "profile", None)), args)
    except KeyboardInterrupt:
        print(f"[{args.cmd}] interrupted: {args.interrupted}", file=sys.stderr)
        return 130
    except ConfigError as e:
        print(f"study {args.cmd}: bad input: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BadResult as e:
        print(f"study {args.cmd}: bad result (that run counts as failed; ./study run or validate runs it again): {e}",
              file=sys.stderr)
        return 1
    except LockHeld as e:
        print(f"study {args.cmd}: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except RunFailed as e:
        print(f"study {args.cmd}: {e}", file=sys.stderr)
        return 1
    except OSError as e:          # a full or read-only disk, an unreachable scheduler: one line, no traceback
        where = "" if e.filename else f" (in {results / getattr(args, 'profile', '')})"
        print(f"study {args.cmd}: {e}{where}", file=sys.stderr)
        return 1
