"""The pipeline's commands: check-config, reference-run, design, run, collect, analyze, validate, report (the
steps ./run_all.sh chains: CHAINS by the profile's calibration, after reference-run for a profile with a
budget; calibrate is cli.calibration's)."""
import os
import sys

from core import config, layout, names
from core.jsonio import read_json, write_json
from cli.common import backend_options, failed_runs, jobs_option, keeper, load_jobs, make_runner, need, owned

CHAINS = {"lhs": ("design", "run", "collect", "analyze", "validate", "report"),
          "sequential": ("calibrate", "collect", "analyze", "validate", "report")}   # ./run_all.sh's steps


def cmd_check_config(study, args):
    cfg = study.config
    prof = cfg["profiles"][args.profile]
    if args.chain:
        print(" ".join((("reference-run",) if prof.get("budget") else ()) + CHAINS[prof["calibration"]]))
        return 0
    print(f"config OK: {cfg['_path']} (sha256 {cfg['_hash']})")
    print(f"profile {args.profile}: {prof['description']}; shapes {prof['shapes']}, {prof['doe_points']} design points")
    for rig in names.SCALED_RIGS:
        notes = config.scale_notes(cfg, rig, args.profile)
        if notes:
            print(f"  {rig} scaled: " + ", ".join(f"{k} {a} -> {b}" for k, (a, b) in notes.items()))
    return 0


def cmd_reference_run(study, args):
    budget = study.config["profiles"][args.profile].get("budget")
    if not budget:
        print(f"reference-run: profile {args.profile} has no budget ([profiles.{args.profile}] budget); nothing timed")
        return 0
    from doe import reference_run
    from postproc.budget import command
    print(f"reference-run: {command(budget)}, timed on this machine (the budget holds where it takes at most "
          f"{budget['reference_cpu_s']:g} CPU s)", flush=True)
    with owned(study.paths.root, "./study reference-run"):
        cpu_s = reference_run.run(study, budget)
    print(f"reference-run: {cpu_s:.0f} CPU s: this machine runs at {budget['reference_cpu_s'] / cpu_s:.2f} x the "
          f"budget's reference ({study.paths.wall_log})")
    return 0


def cmd_design(study, args):
    cfg, paths = study.config, study.paths
    root = paths.root
    from doe import cost, design
    from doe.density import profile_density
    for shape in cfg["profiles"][args.profile]["shapes"]:     # bad input first: the lock below makes the folder
        profile_density(study, shape)
    with owned(root, "./study design"):
        dsg, tables = design.write(study)
    print(f"design: {len(dsg)} Latin hypercube points (seed {cfg['doe']['seed']}) -> {paths.design_csv}")
    fills = " + one shared fill each (batch/fills)" if cfg["doe"]["fill"] == "shared" else ""
    reps = config.replicates(cfg, args.profile)
    runs = sum(len(rows) for rows in tables.values())
    print(f"tables: {len(tables)}, {runs} runs ({len(dsg)} points + {reps} replicates at the centre per test and "
          f"shape){fills} -> {paths.batch}")
    rate = cost.throughput(paths.bench_json)
    per_run, total = cost.design_core_hours(cfg, args.profile, rate)
    print(f"estimated cost ({rate:.2g} sphere-steps/s/core; "
          "per run: its share of a shared fill included):")
    for (test, shape), h in per_run.items():
        print(f"  {test:6s} {shape:>2}-sphere: {h:6.3f} core-h per run x {len(dsg) + reps} "
              f"({len(dsg)} points + {reps} replicates)")
    cores = os.cpu_count() or 1
    print(f"  total {total:.2f} core-h: {total / cores:.2f} h on this machine ({cores} cores), "
          f"{total / 64:.2f} h on 64 cores")
    verify = reps * sum(max(h for (t, _), h in per_run.items() if t == test) for test in {t for t, _ in per_run})
    print(f"  then ./study validate: {reps} verification runs per test at the optimum, at most {verify:.2f} core-h, "
          "and the auger (not estimated here: README, Validation, gives its measured CPU time per speed)")
    paper = cost.paper_calibration(cfg, 2, workers=(cores, 16, 64), rate=rate)
    write_json(paths.cost_estimate, {"profile": args.profile, "config_hash": cfg["_hash"], "total_core_h": total,
                                             "per_run_core_h": {f"{t}_s{s}": h for (t, s), h in per_run.items()},
                                             "paper_calibration": paper})
    for label, key in (("estimated", "estimated"), ("scaled by the reference runs", "scaled_by_reference_runs")):
        if paper[key]:
            lhs, seq = paper[key]["lhs_core_h"], paper[key]["sequential_core_h"]
            print(f"a paper-scale 2-sphere calibration (both tests), {label}: Latin hypercube of "
                  f"{paper['lhs_points']} points {lhs:.1f} core-h; ./study calibrate (default budget "
                  f"{paper['sequential_budget']} points, fewer when it converges) at most {seq:.1f} core-h; wall time "
                  "on N workers: " + ", ".join(f"N={n}: {lhs / n:.1f} h vs {seq / n:.1f} h" for n in paper["workers"]))
    if paper["reference_ratios"]:
        print("  paper-size reference runs (reference/, CPU time as measured, on a machine that may have been "
              "shared): measured / estimated " + ", ".join(f"{t} {r:.2f}x" for t, r in paper["reference_ratios"].items()))
    print(f"  -> {paths.cost_estimate}")
    return 0


def cmd_run(study, args):
    cfg, paths = study.config, study.paths
    root = paths.root
    from doe import design
    from runs import runners
    jobs = load_jobs(root)
    design.check_study(study, jobs)
    runner = make_runner(cfg, args)
    with owned(root, "./study run"):
        runners.reuse_finished(cfg, jobs, paths.calibrate / layout.RUNS)
        failed = runners.run_design(cfg, jobs, runner, cfg["runner"]["retries"])
    if failed:
        print(f"[run] {len(failed)} runs FAILED after {cfg['runner']['retries']} retries (logs kept):", file=sys.stderr)
        for j in failed:
            print(f"  {j.name}: {j.run_dir / names.LOG}", file=sys.stderr)
        return 1
    print("[run] all runs done")
    return 0


def cmd_collect(study, args):
    cfg, paths = study.config, study.paths
    root = paths.root
    from doe import collect
    jobs = load_jobs(study.tables_dir)
    collect.check_study(study, jobs)
    runs, missing = collect.collect(cfg, jobs, root)
    if missing and not args.allow_missing:
        runs_n = sum(not j.is_fill for j in jobs)
        print(f"collect: {len(missing)} of {runs_n} runs are not finished: " + ", ".join(missing[:10])
              + (" ..." if len(missing) > 10 else "") + "\n  run ./study run first (or --allow-missing)",
              file=sys.stderr)
        return 1
    costs = collect.cost_table(runs, collect.fill_cpu_hours(cfg, jobs))
    collect.write(root, runs, costs)
    print(f"collect: {len(runs)} runs -> {paths.runs_csv}")
    if collect.fallbacks(runs):
        print("collect: anchor runs with sides that fell back to the default angle (left out of their aor_deg "
              "and MSE; aor_sides_measured): " + ", ".join(collect.fallbacks(runs)))
    print(costs.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    return 0


def cmd_analyze(study, args):
    cfg, paths = study.config, study.paths
    root = paths.root
    from postproc import analysis
    need(paths.runs_csv, args.profile, "collect")
    summary, shapes, models = analysis.analyze(cfg, root)
    print(shapes[["shape", "bucket_p20", "anchor_p20", "cpu_h_per_sim", "score", "best"]].to_string(index=False))
    for test in ("bucket", "anchor"):
        m = models[summary["best_shape"]][test]
        cv = "n/a" if m.cv_rmse != m.cv_rmse else f"{m.cv_rmse:.3g}"
        print(f"{test} meta-model ({summary['best_shape']}-sphere): terms {m.terms or ['(intercept only)']}, "
              f"R2 {m.r2:.3f}, RMSE {m.rmse:.3g}, CV RMSE {cv}")
    opt = ", ".join(f"{k} {v:.4g}" for k, v in summary["optimum"].items())
    d = summary["desirability"]
    how = summary["method"] if d is None else f"desirability {d:.3f}"
    print(f"optimum ({how}): {opt} -> {paths.analysis}")
    return 0


def validation_point(study):
    """(shape, point {factor: value}, rule, calibrated set {lo, hi} or None, verification folders or None)
    the validation runs at: the sequential calibration's chosen point, or the Latin hypercube's optimum."""
    from doe import freshness, validate
    cfg, paths = study.config, study.paths
    if study.calibrates_sequentially:
        need(paths.calibrate_json, study.profile, "calibrate")
        freshness.check_calibration(paths.root)
        cal = read_json(paths.calibrate_json)
        point, rule, verify = validate.sequential_point(cfg, cal)
        empty = any(v is None for v in cal["set"]["lo"].values())
        return cal["shape"], point, rule, None if empty else {k: cal["set"][k] for k in ("lo", "hi")}, verify
    need(paths.optimum_json, study.profile, "analyze")
    freshness.check_analysis(paths.root)
    opt = read_json(paths.optimum_json)
    return opt["best_shape"], opt["optimum"], f"the desirability optimum of ./study analyze ({opt['method']})", None, None


def cmd_validate(study, args):
    cfg, paths = study.config, study.paths
    root = paths.root
    from doe import study_progress, validate
    from postproc import validation
    shape, point, rule, cal_set, verify = validation_point(study)
    specs = validate.run_specs(study, point, shape, cfg["doe"]["seed"], verify=verify is None)
    jobs, log = args.jobs or os.cpu_count() or 1, (lambda m: print(m, flush=True))
    log(f"[validate] {shape}-sphere at " + ", ".join(f"{k} {v:.4g}" for k, v in point.items()) + f": {rule}")
    log(study_progress.line(study, jobs))
    with owned(root, "./study validate"):
        codes = validate.run_all(cfg, root, specs, jobs, log, keep=keeper(study, shape))
    if failed_runs("validate", codes, paths.validation):
        return 1
    verify_dirs = {t: [f] for t, f in verify.items()} if verify else None
    summary = validation.summarise(cfg, root, shape, point, verify_dirs)
    write_json(paths.point_json, {"shape": shape, "point": point, "rule": rule, "set": cal_set,
                                                         "config_hash": cfg["_hash"]})
    write_json(paths.validation_json, {**summary, "rule": rule})
    v = summary["verification"]
    print(f"verification ({shape}-sphere): bucket {v['bucket']['aor_deg']:.1f} deg "
          f"(lab {v['bucket']['lab_deg']}, paper DEM {v['bucket']['paper_dem_deg']}), anchor "
          f"{v['anchor']['aor_deg']:.1f} deg (lab {v['anchor']['lab_deg']}, paper DEM {v['anchor']['paper_dem_deg']})")
    for rpm, a in summary["auger"].items():
        print(f"auger {rpm} rpm: {a['mass_flow_kg_s']:.3f} kg/s (R2 {a['mass_flow_r2']:.4f}; lab {a['lab_kg_s']}, "
              f"paper DEM {a['paper_dem_kg_s']}; capacity estimate {a['capacity_estimate_kg_s']:.3f} kg/s), "
              f"pile AOR {a['pile_aor_deg']}")
    return 0


def cmd_report(study, args):
    from doe.freshness import check_report_inputs
    from postproc.report import build_report
    need(study.paths.runs_csv, args.profile, "collect")
    check_report_inputs(study)
    print(f"report: {build_report(study.config, study.paths.root)}")
    return 0


def add_commands(sub, command):
    s = command("check-config", "validate the whole config", cmd_check_config)
    s.add_argument("--chain", action="store_true", help="print only the steps ./run_all.sh runs for the profile")
    command("reference-run", "time the budget's reference run on this machine (./run_all.sh's first step)",
            cmd_reference_run, interrupted="the reference run was stopped; the next ./run_all.sh times it again")
    command("design", "seeded Latin hypercube -> design.csv and yade-batch tables", cmd_design)
    backend_options(command("run", "run the design (skips finished runs)", cmd_run,
                            interrupted="the runs in flight are stopped and not counted; ./study run continues "
                                        "from here"))
    s = command("collect", "finished runs -> runs.csv, cost.csv", cmd_collect)
    s.add_argument("--allow-missing", action="store_true", help="write runs.csv even if runs are missing")
    command("analyze", "MSE, shape comparison, stepwise meta-models, desirability optimum", cmd_analyze)
    jobs_option(command("validate", "the auger at 250/450 rpm at the validation point (and its verification)",
                        cmd_validate))
    command("report", "headless HTML report with figures and paper-vs-ours tables", cmd_report)
