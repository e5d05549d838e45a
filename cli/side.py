"""The side studies' commands: fill-bias, rig-check, auger-assumptions, crosscheck (each under
results/<profile>/<its name>/, with its own lock)."""
import os

from core import layout, names
from core.jsonio import write_json
from cli.common import check_shape_and_seeds, jobs_option, owned, parse_sets, rpm_option, seeds_option, sets_option, \
    shape_option

def run_checked(cfg, root, jobs_n, label):
    """Run the tables under `root` (a side study: fill-bias, rig-check) under its lock; returns
    (jobs, failed jobs)."""
    from runs import runners
    from runs.watch import Limits
    jobs = runners.load_jobs(root)
    runners.check_rows(cfg, jobs)
    with owned(root, f"./study {label}"):
        return jobs, runners.run_design(cfg, jobs, runners.LocalRunner(jobs_n, Limits.of(cfg)), cfg["runner"]["retries"])

def side_study(study, args, side, root, label):
    """Write a side study's tables under `root` (side: doe.fill_bias or doe.rig_check), run them
    (run_checked) and write their angles to runs.csv there; returns (angles DataFrame, failed jobs)."""
    from doe.density import profile_density
    cfg = study.config
    check_shape_and_seeds(cfg, args)
    density = profile_density(study, args.shape)
    side.write(study, args.shape, sorted(set(args.seeds)), density)
    jobs, failed = run_checked(cfg, root, args.jobs, label)
    runs = side.angles(cfg, jobs)
    runs.to_csv(root / layout.RUNS_CSV, index=False)
    return runs, failed

def cmd_fill_bias(study, args):
    from doe import fill_bias
    paths = study.paths
    runs, failed = side_study(study, args, fill_bias, paths.fill_bias, "fill-bias")
    verdict = fill_bias.verdict(runs)
    verdict.to_csv(paths.fill_bias_csv, index=False)
    print(verdict.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"fill-bias: {paths.fill_bias_csv}" + (f"; {len(failed)} runs FAILED" if failed else ""))
    return 1 if failed else 0

def cmd_rig_check(study, args):
    from doe import rig_check
    from postproc.rig_check import references, rig_check as verdicts
    cfg, paths = study.config, study.paths
    runs, failed = side_study(study, args, rig_check, paths.rig_check, "rig-check")
    result, table = verdicts(runs, references(cfg, args.shape))
    write_json(paths.rig_check_json, {"profile": args.profile, "shape": args.shape, "seeds": sorted(set(args.seeds)),
                                         "points": rig_check.points(cfg), **result})
    table.to_csv(paths.rig_check_csv, index=False)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    passed = all(r["verdicts"]["pass"] for r in result["rigs"].values())
    print(f"rig-check: {'PASS' if passed else 'FAIL'} -> {paths.rig_check_json}"
          + (f"; {len(failed)} runs FAILED" if failed else ""))
    return 0 if passed and not failed else 1

def run_named(cfg, root, docs, jobs, label):
    """run_many of `docs` under `root`, locked as `./study <label>`; {name: exit code}."""
    from runs.launch import run_many
    from runs.watch import Limits
    with owned(root, f"./study {label}"):
        return run_many(docs, root, Limits.of(cfg), root, jobs or os.cpu_count() or 1, label,
                        log=lambda m: print(m, flush=True))

def cmd_auger_assumptions(study, args):
    import pandas as pd
    from doe import auger_assumptions as aa
    from core import result_schema
    from runs import folder
    cfg, root = study.config, study.paths.auger_assumptions
    rpms = [f"{r:g}" for r in args.rpm] if args.rpm else None
    docs = aa.docs(cfg, args.profile, args.shape, args.only, rpms)
    codes = run_named(cfg, root, docs, args.jobs, "auger-assumptions")
    every = aa.docs(cfg, args.profile, args.shape)       # the table also shows variants finished by earlier calls
    results = {n: result_schema.load("auger", root / n / names.RESULT) for n, doc in every.items()
               if codes.get(n) == 0 or (n not in codes and folder.current(root / n, doc["physics_hash"]))}
    rows = pd.DataFrame(aa.table(cfg, args.profile, results))
    rows.to_csv(study.paths.assumptions_csv, index=False)
    print(rows.drop(columns="what").to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    failed = sorted(n for n, c in codes.items() if c != 0)
    print(f"auger-assumptions: {study.paths.assumptions_csv}" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0

def cmd_crosscheck(study, args):
    from bench import crosscheck_runs as cr
    from postproc.validation import speeds
    cfg, root = study.config, study.paths.crosscheck
    rpms = args.rpm or [float(r) for r in speeds(cfg)]
    docs = cr.docs(cfg, args.profile, args.shape, rpms, sorted(set(args.seeds)), parse_sets(args.set))
    with owned(root, "./study crosscheck"):
        yade, lig, failed = cr.run(cfg, root, docs, args.jobs or os.cpu_count() or 1,
                                   log=lambda m: print(m, flush=True))
    summary = cr.compare(docs, yade, lig)
    write_json(study.paths.crosscheck_json, {"profile": args.profile, "shape": args.shape, "seeds": sorted(set(args.seeds)),
                                          "sets": args.set or [], "rpm": summary})
    print("\n".join(cr.lines(summary)))
    print(f"crosscheck: {study.paths.crosscheck_json}" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


def add_commands(sub, command):
    s = command("auger-assumptions", "the auger rig's assumptions one at a time at Table 2, both speeds",
                cmd_auger_assumptions)
    shape_option(s)
    s.add_argument("--only", action="append", metavar="VARIANT",
                   help="run this variant only (repeatable; default all; the table shows every finished one)")
    rpm_option(s)
    jobs_option(s)
    s = command("crosscheck", "the same auger in YADE and in LIGGGHTS 3.8, side by side", cmd_crosscheck)
    s.add_argument("rig", choices=("auger",))
    rpm_option(s)
    sets_option(s)
    shape_option(s)
    seeds_option(s, [1], "seeds (default 1; two or more give the scatter)")
    jobs_option(s)
    s = command("fill-bias", "does a shared fill bias the angles? corners of the bounds, shared vs own fill",
                cmd_fill_bias)
    shape_option(s)
    seeds_option(s, [11, 12, 13], "fill seeds (default 11 12 13)")
    jobs_option(s)
    s = command("rig-check", "low corner, Table 2, high corner on each calibration rig: does the angle rise "
                "as on the paper's rigs?", cmd_rig_check)
    shape_option(s)
    seeds_option(s, [11, 12], "seeds (default 11 12)")
    jobs_option(s)
