"""`./study calibrate --low-fidelity LOW`: the two-fidelity calibration (doe.calibrate_mf); without
--low-fidelity, ./study calibrate is the single-fidelity one (cli.calibration.cmd_calibrate).
`./study validate-set`: the full-size auger across the set that calibration ends with (doe.validate_set)."""
import os
from pathlib import Path

from core import jsonio, layout, reference
from core.names import FACTORS
from core.params import material_hash
from core.problem import CalibrationProblem
from core.schema import ConfigError

CORE_HOURS = 25.0   # default --core-hours: the cost target for the full-size runs (round 0 included)


def add_options(s):
    """The options of the two-fidelity path on the calibrate subparser."""
    s.add_argument("--low-fidelity", metavar="PROFILE", help="calibrate at this profile's rigs with that profile's "
                   "finished calibration as the low fidelity (two-fidelity rounds of --batch full-size points; "
                   "default --batch 1: one point is a run on each rig)")
    s.add_argument("--campaign", help="with --low-fidelity: folder of the committed full-size runs and rounds.json "
                   "(default reference/<profile>_calibration/s<shape>)")
    s.add_argument("--core-hours", type=float, default=CORE_HOURS, help="with --low-fidelity: most core-hours of "
                   f"full-size runs, the committed references included (default {CORE_HOURS:g})")


def cmd_calibrate(study, args):
    from cli.common import check_shape_and_seeds, command_line, make_runner, owned
    from doe import calibrate, calibrate_mf, committed, cost, multifidelity
    from doe.density import profile_density
    cfg, paths = study.config, study.paths
    check_shape_and_seeds(cfg, args, seeds=False)
    from core.names import PROFILES
    if args.low_fidelity not in PROFILES or args.low_fidelity == args.profile:
        raise ConfigError("--low-fidelity", args.low_fidelity, f"one of {list(PROFILES)} other than --profile")
    q = args.batch if args.batch is not None else 1
    for key, value, least in (("--batch", q, 1), ("--budget", args.budget, 1), ("--core-hours", args.core_hours, 0)):
        if value < least or value != value:
            raise ConfigError(key, value, f"a number >= {least}")
    root = paths.calibrate_mf
    campaign = Path(args.campaign).resolve() if args.campaign else calibrate_mf.campaign_dir(cfg, args.profile, args.shape)
    low_study = study.sibling(args.low_fidelity)
    low, low_table = calibrate_mf.low_data(low_study, args.shape)
    density = profile_density(study, args.shape)
    rounds = calibrate_mf.Rounds(study, args.shape, campaign, make_runner(cfg, args), command_line(), density,
                                 log=lambda m: print(m, flush=True))
    round0 = committed.points(committed.runs_table(cfg, calibrate_mf.reference_folders(cfg, args.shape, campaign),
                                                   args.profile, args.shape))
    if round0.empty:
        raise ConfigError("--profile", args.profile, f"a profile with committed full-size runs of shape {args.shape} "
                          f"of the study's material in {layout.reference_dir(cfg)} or {campaign} (round 0)")
    with owned(root, "./study calibrate --low-fidelity"):
        sds, source = calibrate_mf.high_seed_sd(cfg, campaign, round0)
        sds_low, source_low = calibrate.seed_sd(low_study, low_study.paths.calibrate)
        print(f"[calibrate] two-fidelity, {args.shape}-sphere: low {args.low_fidelity} ({len(low_table)} runs, seed "
              f"sd from {source_low}), high {args.profile} ({len(round0)} committed points; seed sd: {source}); "
              f"batches of {q}, budget {args.budget} points / {args.core_hours:g} core-h; campaign {campaign}",
              flush=True)
        problem = CalibrationProblem.of(cfg, sds)
        afford = calibrate_mf.affordable(cfg, args.profile, args.shape, campaign, args.core_hours)
        records = multifidelity.run_rounds(rounds, low, round0, problem, sds_low, q, args.budget, state=rounds.state(),
                                           afford=afford)
        high = calibrate_mf.high_table(cfg, args.profile, args.shape, campaign)
        calibrate_mf.rounds_table(records).to_csv(root / layout.ROUNDS_CSV, index=False)
        doc = calibrate_mf.summary(cfg, args.profile, args.low_fidelity, args.shape, records, problem, sds_low, high,
                                   low_table, args.budget, args.core_hours, cost.throughput(paths.bench_json))
        for where in (root, campaign):                     # the campaign's copy feeds ./study report
            jsonio.write_json(where / layout.CALIBRATE_JSON, doc)
        reference.record(campaign, material_hash(cfg))
    last, check, spent = records[-1], doc["set_check"], doc["cost_core_h"]
    print(f"[calibrate] {len(records)} rounds, {last['points']} full-size points, "
          f"{'done (set check passed, set converged)' if last['done'] else 'stopped by the budget'}; forms "
          f"{last['forms']}; set: " + ", ".join(f"{f} [{last['set']['lo'][f]:.3g}, {last['set']['hi'][f]:.3g}]"
                                                 for f in FACTORS)
          + f"; set check {check['matched']} of {check['checked']}; full-size {spent['high']:.1f} core-h "
          f"({spent['high_runs']} runs), low {spent['low']:.1f} core-h -> {root / layout.CALIBRATE_JSON}")
    return 0


def cmd_validate_set(study, args):
    """./study validate-set: the full-size auger across the two-fidelity set (doe.validate_set)."""
    from cli.common import check_shape_and_seeds, command_line, failed_runs, owned
    from doe import calibrate_mf, validate, validate_set
    from doe.density import profile_density
    from doe.keeper import Keeper
    from postproc import validation_set
    cfg, paths = study.config, study.paths
    check_shape_and_seeds(cfg, args, seeds=False)
    campaign = Path(args.campaign).resolve() if args.campaign else calibrate_mf.campaign_dir(cfg, args.profile, args.shape)
    cal = campaign / layout.CALIBRATE_JSON
    doc = jsonio.read_json(cal) if cal.is_file() and reference.usable(cfg, [campaign]) else None
    if doc is None or "validation_points" not in doc:
        raise ConfigError("--campaign", str(campaign), "a folder with the calibrate.json (with validation_points) of "
                          f"./study calibrate --profile {args.profile} --shape {args.shape} --low-fidelity quick, of the "
                          "study's material (calibrate resumes from the committed runs and rewrites it)")
    points, log = doc["validation_points"], (lambda m: print(m, flush=True))
    specs = validate_set.specs(cfg, args.profile, args.shape, points, profile_density(study, args.shape))
    root = paths.calibrate_mf
    log(f"[validate-set] {len(points)} points x {len(specs) // len(points)} speeds: {validate_set.RULE}")
    with owned(root, "./study validate-set"):
        codes = validate.run_all(cfg, root, specs, args.jobs or os.cpu_count() or 1, log,
                                 keep=Keeper(cfg, campaign, command_line(), log=log))
    if failed_runs("validate-set", codes, root / layout.VALIDATION):
        return 1
    summary = validation_set.summarise(cfg, root / layout.VALIDATION, args.shape, points, validate_set.RULE)
    for where in (root, campaign):                 # the campaign's copy feeds ./study report
        jsonio.write_json(where / layout.VALIDATION_SET_JSON, summary)
    print(f"[validate-set] {validation_set.sentence(summary)} -> {campaign / layout.VALIDATION_SET_JSON}")
    return 0


def add_validate_set(command):
    """The validate-set subcommand."""
    from cli.common import jobs_option, shape_option
    s = command("validate-set", "the full-size auger at 250 and 450 rpm across the two-fidelity calibrated set "
                "(after ./study calibrate --low-fidelity)", cmd_validate_set, profile="paper",
                interrupted="the runs in flight are stopped; ./study validate-set resumes from the committed runs")
    shape_option(s)
    jobs_option(s)
    s.add_argument("--campaign", help="folder of the committed campaign (default reference/<profile>_calibration/s<shape>)")
    return s
