"""`./study calibrate`: the sequential calibration's command, its defaults from the profile."""
import os

from core import config
from core.problem import CalibrationProblem
from core.schema import ConfigError
from cli import multifidelity
from cli.common import backend_options, check_shape_and_seeds, keeper, make_runner, owned

CALIBRATE_DEFAULTS = {"shape": 2, "init": 8, "check": 0}    # without a profile's [sequential] table


def calibrate_defaults(cfg, args):
    """--shape, --init, --budget, --check not given: the profile's `sequential` values, else the defaults."""
    from doe.cost import SEQUENTIAL_BUDGET
    seq = config.sequential(cfg, args.profile) or {**CALIBRATE_DEFAULTS, "budget": SEQUENTIAL_BUDGET}
    for key in ("shape", "init", "budget", "check"):
        if getattr(args, key) is None:
            setattr(args, key, seq[key])

def cmd_calibrate(study, args):
    cfg = study.config
    calibrate_defaults(cfg, args)
    if args.low_fidelity:
        return multifidelity.cmd_calibrate(study, args)
    from doe import calibrate, study_progress
    from doe.density import profile_density
    check_shape_and_seeds(cfg, args, seeds=False)
    q = args.batch if args.batch is not None else args.jobs or os.cpu_count() or 1
    for key, value, least in (("--batch", q, 1), ("--init", args.init, 2), ("--budget", args.budget, args.init),
                              ("--check", args.check, 0)):
        if value < least:
            raise ConfigError(key, value, f"an integer >= {least}")
    top, root = study.paths.root, study.paths.calibrate
    density = profile_density(study, args.shape)
    workers = args.jobs or os.cpu_count() or 1
    rounds = calibrate.Rounds(study, args.shape, make_runner(cfg, args), density, log=lambda m: print(m, flush=True),
                              progress=lambda: study_progress.line(study, workers), keep=keeper(study, args.shape))
    with owned(root, "./study calibrate"):
        sds, source = calibrate.seed_sd(study, root)
        print(f"[calibrate] {args.shape}-sphere, {args.init} initial points, batches of {q}, budget {args.budget} "
              f"points (each run on both rigs); seed sd from {source}", flush=True)
        records, versus, checked = calibrate.calibrate(
            study, CalibrationProblem.of(cfg, sds), args.shape, rounds, n_init=args.init, q=q, budget=args.budget,
            lhs=calibrate.lhs_runs(top, args.shape), check=args.check, check_evaluate=rounds.check)
    last = records[-1]
    print(f"[calibrate] {len(records)} rounds, {last['points']} points ({2 * last['points']} runs), "
          f"{'converged' if last['converged'] else 'budget spent'}; calibrated set: "
          + ", ".join(f"{f} [{last['set']['lo'][f]:.3g}, {last['set']['hi'][f]:.3g}]" for f in last["set"]["lo"])
          + f" -> {study.paths.rounds_csv}")
    if versus:
        n = versus["points_to_lhs_tightness"]
        print(f"[calibrate] the {versus['lhs_points']}-point Latin hypercube in {top} keeps "
              f"{100 * versus['lhs_set']['acceptance']:.3g} % of the box, these rounds "
              f"{100 * last['set']['acceptance']:.3g} % at {last['points']} points: "
              + (f"as tight from {n} points on" if n else
                 "its set is empty (no part of the box matches both targets), nothing to compare"
                 if versus["lhs_set"]["acceptance"] == 0 else "not as tight yet"))
    if checked:
        print(f"[calibrate] set check: {checked['matched']} of {checked['checked']} points drawn from the calibrated "
              "set match both lab bands as run" if checked["checked"] else
              "[calibrate] set check: the calibrated set is empty, nothing to run")
    return 0


def add_commands(sub, command):
    from doe.cost import SEQUENTIAL_BUDGET
    s = command("calibrate", "sequential calibration: Gaussian-process rounds aimed at the calibrated set",
                cmd_calibrate, interrupted="the runs in flight are stopped; ./study calibrate resumes at this round "
                                           "(with --low-fidelity: from the committed runs)")
    s.add_argument("--shape", type=int, help="kernel shape (default: the profile's sequential.shape, else 2)")
    s.add_argument("--budget", type=int, help="most design points, each run on both rigs (default: the profile's "
                   f"sequential.budget, else {SEQUENTIAL_BUDGET})")
    s.add_argument("--batch", type=int, help="points per round (default: --jobs, else the cores; with --scheduler, "
                   "give the cluster's worker count)")
    s.add_argument("--init", type=int, help="points of the initial Latin hypercube (default: the profile's "
                   "sequential.init, else 8)")
    s.add_argument("--check", type=int, help="after the last round, run this many points drawn from the "
                   "calibrated set on both rigs (fresh seeds) and count those matching the lab (default: the "
                   "profile's sequential.check, else 0)")
    backend_options(s)
    multifidelity.add_options(s)
    multifidelity.add_validate_set(command)
