"""`./study table4`: paper Table 4 at one parameter set, the auger's streams then the piles
replayed from them (doe.table4), kept in the repository as they finish and checkpoint."""
import os
from pathlib import Path

from core import jsonio, layout, reference
from core.schema import ConfigError


def point_of(cfg, profile, shape, tag):
    """The friction factors of parameter set `tag` (doe.table4): None for Table 2, else that validation
    point of the two-fidelity campaign's calibrate.json; ConfigError naming the tags there are."""
    from doe import calibrate_mf, table4
    if tag == table4.TABLE2:
        return None
    path = calibrate_mf.campaign_dir(cfg, profile, shape) / layout.CALIBRATE_JSON
    doc = jsonio.read_json(path) if path.is_file() and reference.usable(cfg, [path.parent]) else {}
    points = doc.get("validation_points") or {}
    if tag not in points:
        raise ConfigError("--at", tag, f"{table4.TABLE2} (the paper's Table 2) or a validation point of {path}: "
                          f"{sorted(points) or 'none yet (./study calibrate --low-fidelity quick makes them)'}")
    return points[tag]


def cmd_table4(study, args):
    from cli.common import check_shape_and_seeds, check_threads, command_line, failed_runs, owned
    from doe import table4, validate
    from doe.density import profile_density
    from doe.keeper import Keeper
    from postproc import table4 as layout4
    cfg = study.config
    check_shape_and_seeds(cfg, args, seeds=False)
    if args.seeds < 1:
        raise ConfigError("--seeds", args.seeds, "an integer >= 1 (replay seeds per speed)")
    check_threads(args)
    rpms = table4.pile_speeds(cfg, [f"{r:g}" for r in args.rpm or ()])
    point = point_of(cfg, args.profile, args.shape, args.at)
    campaign = Path(args.campaign).resolve() if args.campaign else layout4.table4_dir(cfg)
    density = profile_density(study, args.shape)
    root, log = study.paths.root / layout.TABLE4, (lambda m: print(m, flush=True))
    keep = Keeper(cfg, campaign, command_line(), log=log)
    jobs = args.jobs or os.cpu_count() or 1
    streams = table4.stream_specs(cfg, args.profile, args.shape, args.at, point, density, rpms)
    piles = table4.pile_specs(cfg, args.profile, args.shape, args.at, point, density, args.seeds, campaign, rpms)
    kept = table4.kept_streams(cfg, streams, campaign)
    after = {n: Path(s[1]["stream_file"]).parent.name for n, s in piles.items()}      # a pile needs its stream kept
    after = {n: stream for n, stream in after.items() if stream not in kept}
    log(f"[table4] at {args.at}: {', '.join(streams)}, then {', '.join(piles)}; kept in {campaign}")
    with owned(root, "./study table4"):
        codes = validate.run_all(cfg, root, {**streams, **piles}, jobs, log, keep=keep, after=after,
                                 threads=args.threads)
        if failed_runs("table4", codes, root / layout.VALIDATION):
            return 1
    rows = [r for r in layout4.layout_rows(cfg, layout4.pile_runs(cfg, campaign)) if r["n_runs"]]
    for r in rows:
        print(f"[table4] {r['set']}, {r['rpm']} rpm, {r['mass_kg']:g} kg: ours {r['ours_deg']:.2f} deg "
              f"({r['n_runs']} runs), lab {r['lab_deg']}, the paper's DEM {r['paper_dem_deg']}")
    return 0


def add_commands(sub, command):
    from cli.common import jobs_option, rpm_option, shape_option, threads_option
    s = command("table4", "paper Table 4 at one parameter set: the full-size auger's outlet streams at each speed, "
                "replayed onto the steel plate into piles measured at each mass", cmd_table4, profile="paper",
                interrupted="the runs in flight are stopped; ./study table4 resumes from the kept runs and checkpoints")
    shape_option(s)
    jobs_option(s)
    s.add_argument("--at", default="t2", help="parameter set: t2 (the paper's Table 2, default) or a validation "
                   "point of the two-fidelity calibration (e.g. nearest)")
    s.add_argument("--seeds", type=int, default=1, help="replay seeds per speed (default 1)")
    s.add_argument("--campaign", help="folder the runs are kept in (default reference/table4)")
    rpm_option(s, "only this speed of the lab's piles [rpm] (repeatable; default all)")
    threads_option(s, "YADE's OpenMP threads per run (default 1): a pour's wall time falls, its CPU does not; "
                   "--jobs 1 --threads 2 gives one pour both cores")
    return s
