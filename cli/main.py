"""./study: one command line for the whole study (`./study -h` lists the steps)."""
import argparse
import contextlib
import json
import os
import sys
from pathlib import Path

from cli import multifidelity
from core import config, layout, names
from core.jsonio import read_json, write_json
from core.schema import ConfigError

EXIT_BAD_INPUT = 2


def cmd_check_config(cfg, args):
    prof = cfg["profiles"][args.profile]
    print(f"config OK: {cfg['_path']} (sha256 {cfg['_hash']})")
    print(f"profile {args.profile}: {prof['description']}; shapes {prof['shapes']}, {prof['doe_points']} design points")
    for rig in names.SCALED_RIGS:
        notes = config.scale_notes(cfg, rig, args.profile)
        if notes:
            print(f"  {rig} scaled: " + ", ".join(f"{k} {a} -> {b}" for k, (a, b) in notes.items()))
    return 0


def cmd_clumps(cfg, args):
    from geometry import export, meshes
    from physics import clumps
    rows = [clumps.describe(cfg, s) for s in sorted(cfg["clumps"], key=int)]
    if args.export:
        for r in rows:
            pts, tris = meshes.clump_mesh(clumps.template(cfg, r["shape"]))
            for ext in ("stl", "vtk"):
                export.write_mesh(Path(args.export) / f"clump_{r['shape']}.{ext}", pts, tris)
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    t1 = rows[0]["table1_mm"]
    print(f"{'shape':>5} {'n':>3} {'volume mm3':>10} {'(sum of spheres)':>16} {'mass g':>7} "
          f"{'I1..I3 [1e-9 kg m2]':>22} {'H x W x D mm':>20}")
    for r in rows:
        d = r["dims_mm"]
        inertia = " ".join(f"{i * 1e9:.2f}" for i in r["principal_inertia_kg_m2"])
        print(f"{r['shape']:>5} {r['n_spheres']:>3} {r['volume_m3'] * 1e9:>10.1f} "
              f"{r['volume_sum_of_spheres_m3'] * 1e9:>16.1f} {r['mass_kg'] * 1e3:>7.3f} {inertia:>22} "
              f"{d['height_mm']:>6.2f} x {d['width_mm']:.2f} x {d['depth_mm']:.2f}")
    print(f"Table 1 kernel: H {t1['height_mm']} mm, width {t1['large_width_mm']} / {t1['small_width_mm']} mm, "
          f"depth {t1['large_depth_mm']} / {t1['small_depth_mm']} mm, mass {rows[0]['table1_mass_kg'] * 1e3:.2f} g")
    if args.export:
        print(f"meshes written to {args.export}/clump_<n>.stl|vtk")
    return 0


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


def cmd_run_one(cfg, args):
    from core.params import child_input
    from runs import folder, procs
    from runs.launch import run_one
    out = folder.check_out(args.out, args.force)
    explicit = parse_sets(args.set)
    explicit["profile"] = args.profile
    if args.shape is not None:
        explicit["shape"] = args.shape
    if explicit.get("fill_file"):                  # the run's folder is its working directory
        explicit["fill_file"] = str(Path(str(explicit["fill_file"])).resolve())
        if not Path(explicit["fill_file"]).is_file():
            raise ConfigError("fill_file", explicit["fill_file"], "the fill.npz of a save_fill=1 run")
    doc = child_input(cfg, args.rig, explicit, out.name)          # a bad parameter stops here, nothing written
    try:
        with procs.Children(out):
            rc = run_one(doc, out, cfg["runner"]["run_timeout_s"])
    except KeyboardInterrupt:
        print(f"run-one {args.rig}: interrupted, the YADE run was stopped", file=sys.stderr)
        return 130
    why = folder.problem(out)
    if rc != 0 or why:
        print(f"run-one {args.rig} FAILED (exit {rc}{'; ' + why if why else ''}); log: {out / names.LOG}",
              file=sys.stderr)
        tail = (out / names.LOG).read_text().splitlines()[-15:] if (out / names.LOG).exists() else []
        print("\n".join(tail), file=sys.stderr)
        return rc or 1
    res = read_json(out / names.RESULT)
    print(json.dumps({k: v for k, v in res.items() if not isinstance(v, (list, dict))}, indent=1))
    return 0


def cmd_design(cfg, args):
    from doe import cost, design
    root = layout.results_dir(args.profile)
    dsg, tables = design.write(cfg, args.profile, root)
    print(f"design: {len(dsg)} Latin hypercube points (seed {cfg['doe']['seed']}) -> {root / 'design.csv'}")
    fills = " + one shared fill each (batch/fills)" if cfg["doe"]["fill"] == "shared" else ""
    reps = config.replicates(cfg, args.profile)
    runs = sum(len(rows) for rows in tables.values())
    print(f"tables: {len(tables)}, {runs} runs ({len(dsg)} points + {reps} replicates at the centre per test and "
          f"shape){fills} -> {root / layout.BATCH}")
    per_run, total = cost.design_core_hours(cfg, args.profile)
    print(f"estimated cost ({cost.throughput():.2g} sphere-steps/s/core; "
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
    paper = cost.paper_calibration(cfg, 2, workers=(cores, 16, 64))
    write_json(root / layout.COST_ESTIMATE, {"profile": args.profile, "config_hash": cfg["_hash"], "total_core_h": total,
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
    print(f"  -> {root / layout.COST_ESTIMATE}")
    return 0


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
    if args.backend == "dask":
        return runners.DaskRunner(args.jobs, cfg["runner"]["run_timeout_s"], args.scheduler)
    return runners.LocalRunner(args.jobs)


def cmd_run(cfg, args):
    from doe import design
    from runs import runners
    root = layout.results_dir(args.profile)
    jobs = load_jobs(root)
    if not jobs:
        raise ConfigError("--profile", args.profile, f"a profile with tables in {root / 'batch'}: run ./study design first")
    runners.check_rows(cfg, jobs)                      # values in range first, then the match with design.csv
    design.check_tables(cfg, args.profile, root, jobs)
    runner = make_runner(cfg, args)
    try:
        with owned(root, "./study run"):
            runners.reuse_finished(cfg, jobs, root / layout.CALIBRATE / layout.RUNS)
            failed = runners.run_design(cfg, jobs, runner, cfg["runner"]["retries"])
    except KeyboardInterrupt:
        print("[run] interrupted: the runs in flight are stopped and not counted; ./study run continues from here",
              file=sys.stderr)
        return 130
    if failed:
        print(f"[run] {len(failed)} runs FAILED after {cfg['runner']['retries']} retries (logs kept):", file=sys.stderr)
        for j in failed:
            print(f"  {j.name}: {j.run_dir / names.LOG}", file=sys.stderr)
        return 1
    print("[run] all runs done")
    return 0


def cmd_collect(cfg, args):
    from doe import collect
    root = layout.results_dir(args.profile)
    jobs = load_jobs(root)
    runs, missing = collect.collect(cfg, jobs)
    if missing and not args.allow_missing:
        runs_n = sum(not j.is_fill for j in jobs)
        print(f"collect: {len(missing)} of {runs_n} runs are not finished: " + ", ".join(missing[:10])
              + (" ..." if len(missing) > 10 else "") + "\n  run ./study run first (or --allow-missing)",
              file=sys.stderr)
        return 1
    tmp = root / "runs.csv.tmp"
    runs.to_csv(tmp, index=False)
    tmp.replace(root / layout.RUNS_CSV)
    costs = collect.cost_table(runs, collect.fill_cpu_hours(cfg, jobs))
    costs.to_csv(root / "cost.csv", index=False)
    print(f"collect: {len(runs)} runs -> {root / 'runs.csv'}")
    print(costs.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    return 0


def cmd_analyze(cfg, args):
    from postproc import analysis
    root = layout.results_dir(args.profile)
    need(root / layout.RUNS_CSV, args.profile, "collect")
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
    print(f"optimum ({how}): {opt} -> {root / 'analysis'}")
    return 0


def cmd_validate(cfg, args):
    from bench.crosscheck_runs import validation_twins
    from doe import validate
    from postproc import validation
    root = layout.results_dir(args.profile)
    need(root / layout.ANALYSIS / "optimum.json", args.profile, "analyze")
    opt = read_json(root / layout.ANALYSIS / "optimum.json")
    specs = validate.run_specs(cfg, args.profile, opt["optimum"], opt["best_shape"], cfg["doe"]["seed"], root)
    jobs, log = args.jobs or os.cpu_count() or 1, (lambda m: print(m, flush=True))
    try:
        with owned(root, "./study validate"):
            codes = validate.run_all(cfg, root, specs, jobs, log)
            if all(c == 0 for c in codes.values()):
                validation_twins(cfg, root, specs, jobs, log)
    except KeyboardInterrupt:
        print("[validate] interrupted: the runs in flight are stopped and not counted", file=sys.stderr)
        return 130
    failed = [n for n, c in codes.items() if c != 0]
    if failed:
        print(f"[validate] FAILED: {', '.join(failed)} (logs in {root / 'validation'})", file=sys.stderr)
        return 1
    summary = validation.summarise(cfg, root, opt["best_shape"], opt["optimum"])
    write_json(root / layout.VALIDATION / "validation.json", summary)
    v = summary["verification"]
    print(f"verification ({opt['best_shape']}-sphere): bucket {v['bucket']['aor_deg']:.1f} deg "
          f"(lab {v['bucket']['lab_deg']}, paper DEM {v['bucket']['paper_dem_deg']}), anchor "
          f"{v['anchor']['aor_deg']:.1f} deg (lab {v['anchor']['lab_deg']}, paper DEM {v['anchor']['paper_dem_deg']})")
    for rpm, a in summary["auger"].items():
        print(f"auger {rpm} rpm: {a['mass_flow_kg_s']:.3f} kg/s (R2 {a['mass_flow_r2']:.4f}; lab {a['lab_kg_s']}, "
              f"paper DEM {a['paper_dem_kg_s']}; capacity estimate {a['capacity_estimate_kg_s']:.3f} kg/s), "
              f"pile AOR {a['pile_aor_deg']}")
    return 0


def cmd_report(cfg, args):
    from postproc.report import build_report
    root = layout.results_dir(args.profile)
    need(root / layout.RUNS_CSV, args.profile, "collect")
    print(f"report: {build_report(cfg, root)}")
    return 0


def cmd_bench(cfg, args):
    from bench import rates as bench
    out = layout.results_dir("bench")
    print(f"bench: {args.profile}-scale 2-sphere bucket, {args.steps} steps settled + {args.steps} discharging "
          f"(the fill comes first: minutes at paper scale) -> {out}", flush=True)
    r = bench.run_bench(cfg, out, args.steps, cfg["runner"]["run_timeout_s"], args.profile)
    rate = r["sphere_steps_per_s_core"]
    print(f"ours      {rate['settled']:.3g} sphere-steps/s/core settled, {rate['discharge']:.3g} discharging "
          f"({r['bed']['spheres']} spheres, dt {r['bed']['dt_s']:.3g} s, doe.fill = {r['fill']})")
    print(f"bare YADE {r['bare_yade_sphere_steps_per_s_core']:.3g} -> overhead ratio {r['overhead_ratio']:.3f} "
          f"(1.0 = none; the same saved bed, each in a fresh process)")
    sp = r["fresh_process_speedup"]
    print(f"          the bed reloaded in a fresh process vs in the process that poured it: {sp['settled']:.2f}x "
          f"settled, {sp['discharge']:.2f}x discharging; CPU s of the fill: "
          + ", ".join(f"{k} {v:.0f}" for k, v in r["fill_cpu_s_by_start"].items()))
    if r["liggghts_sphere_steps_per_s_core"]:
        print(f"LIGGGHTS  {r['liggghts_sphere_steps_per_s_core']:.3g} -> YADE/LIGGGHTS {r['yade_over_liggghts']:.3f}")
    else:
        print(f"LIGGGHTS  {r['liggghts']}")
    for test, per in r["core_h_per_run"].items():
        print(f"{test}: " + ", ".join(f"{s}-sphere {h:.3f} core-h ({r['core_h_source'][f'{test}_{s}']})"
                                      for s, h in per.items()))
    print(f"paper design: {r['paper_design_core_h']:.0f} core-h = {r['paper_design_h_on_2_cores']:.0f} h on 2 cores, "
          f"{r['paper_design_h_on_64_cores']:.1f} h on 64 -> {out / 'bench.json'}")
    return 0


def check_shape_and_seeds(cfg, args, seeds=True):
    """Bad-input errors for --shape (a clump template) and --seeds (2 or more, >= 0)."""
    if str(args.shape) not in cfg["clumps"]:
        raise ConfigError("--shape", args.shape, f"one of the clump templates {sorted(int(k) for k in cfg['clumps'])}")
    if seeds and (len(set(args.seeds)) < 2 or min(args.seeds) < 0):
        raise ConfigError("--seeds", args.seeds, "at least 2 different seeds >= 0 (the scatter needs them)")


def run_checked(cfg, root, jobs_n, label):
    """Run the tables under `root` (a side study: fill-bias, rig-check) under its lock; returns
    (jobs, failed jobs), or None when interrupted."""
    from runs import runners
    jobs = runners.load_jobs(root)
    runners.check_rows(cfg, jobs)
    try:
        with owned(root, f"./study {label}"):
            return jobs, runners.run_design(cfg, jobs, runners.LocalRunner(jobs_n), cfg["runner"]["retries"])
    except KeyboardInterrupt:
        print(f"[{label}] interrupted: the runs in flight are stopped and not counted", file=sys.stderr)
        return None


def side_study(cfg, args, study, label):
    """Write a side study's tables under results/<profile>/<label> (study: doe.fill_bias or
    doe.rig_check), run them (run_checked) and write their angles to runs.csv there; returns
    (root, angles DataFrame, failed jobs), or None when interrupted."""
    from doe.density import profile_density
    check_shape_and_seeds(cfg, args)
    root = layout.results_dir(args.profile) / label.replace("-", "_")
    density = profile_density(cfg, args.profile, args.shape, layout.results_dir(args.profile))
    study.write(cfg, args.profile, args.shape, sorted(set(args.seeds)), root, density)
    done = run_checked(cfg, root, args.jobs, label)
    if done is None:
        return None
    jobs, failed = done
    runs = study.angles(cfg, jobs)
    runs.to_csv(root / layout.RUNS_CSV, index=False)
    return root, runs, failed


def cmd_fill_bias(cfg, args):
    from doe import fill_bias
    done = side_study(cfg, args, fill_bias, "fill-bias")
    if done is None:
        return 130
    root, runs, failed = done
    verdict = fill_bias.verdict(runs)
    verdict.to_csv(root / "fill_bias.csv", index=False)
    print(verdict.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"fill-bias: {root / 'fill_bias.csv'}" + (f"; {len(failed)} runs FAILED" if failed else ""))
    return 1 if failed else 0


def cmd_rig_check(cfg, args):
    from doe import rig_check
    from postproc.rig_check import references, rig_check as verdicts
    done = side_study(cfg, args, rig_check, "rig-check")
    if done is None:
        return 130
    root, runs, failed = done
    result, table = verdicts(runs, references(args.shape))
    write_json(root / "rig_check.json", {"profile": args.profile, "shape": args.shape, "seeds": sorted(set(args.seeds)),
                                         "points": rig_check.points(cfg), **result})
    table.to_csv(root / "rig_check.csv", index=False)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    passed = all(r["verdicts"]["pass"] for r in result["rigs"].values())
    print(f"rig-check: {'PASS' if passed else 'FAIL'} -> {root / 'rig_check.json'}"
          + (f"; {len(failed)} runs FAILED" if failed else ""))
    return 0 if passed and not failed else 1


def cmd_calibrate(cfg, args):
    if args.low_fidelity:
        return multifidelity.cmd_calibrate(cfg, args)
    from doe import calibrate
    from doe.density import profile_density
    check_shape_and_seeds(cfg, args, seeds=False)
    q = args.batch if args.batch is not None else args.jobs or os.cpu_count() or 1
    for key, value, least in (("--batch", q, 1), ("--init", args.init, 2), ("--budget", args.budget, args.init),
                              ("--check", args.check, 0)):
        if value < least:
            raise ConfigError(key, value, f"an integer >= {least}")
    top = layout.results_dir(args.profile)
    root = top / layout.CALIBRATE
    density = profile_density(cfg, args.profile, args.shape, top)
    rounds = calibrate.Rounds(cfg, args.profile, args.shape, root, make_runner(cfg, args), density,
                              log=lambda m: print(m, flush=True))
    try:
        with owned(root, "./study calibrate"):
            sds, source = calibrate.seed_sd(cfg, top, root)
            print(f"[calibrate] {args.shape}-sphere, {args.init} initial points, batches of {q}, budget {args.budget} "
                  f"points (each run on both rigs); seed sd from {source}", flush=True)
            records, versus, checked = calibrate.calibrate(cfg, args.profile, args.shape, args.budget, q, args.init,
                                                           root, rounds, sds, calibrate.lhs_runs(top, args.shape),
                                                           args.check, rounds.check)
    except KeyboardInterrupt:
        print("[calibrate] interrupted: the runs in flight are stopped; ./study calibrate resumes at this round",
              file=sys.stderr)
        return 130
    last = records[-1]
    print(f"[calibrate] {len(records)} rounds, {last['points']} points ({2 * last['points']} runs), "
          f"{'converged' if last['converged'] else 'budget spent'}; calibrated set: "
          + ", ".join(f"{f} [{last['set']['lo'][f]:.3g}, {last['set']['hi'][f]:.3g}]" for f in last["set"]["lo"])
          + f" -> {root / 'rounds.csv'}")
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


def run_named(cfg, root, docs, jobs, label):
    """run_many of `docs` under `root`, locked as `./study <label>`; {name: exit code}, None when interrupted."""
    from runs.launch import run_many
    try:
        with owned(root, f"./study {label}"):
            return run_many(docs, root, cfg["runner"]["run_timeout_s"], root, jobs or os.cpu_count() or 1, label,
                            log=lambda m: print(m, flush=True))
    except KeyboardInterrupt:
        print(f"[{label}] interrupted: the runs in flight are stopped and not counted", file=sys.stderr)
        return None


def cmd_auger_assumptions(cfg, args):
    import pandas as pd
    from doe import auger_assumptions as aa
    from core import result_schema
    from runs import folder
    root = layout.results_dir(args.profile) / "auger_assumptions"
    rpms = [f"{r:g}" for r in args.rpm] if args.rpm else None
    docs = aa.docs(cfg, args.profile, args.shape, args.only, rpms)
    codes = run_named(cfg, root, docs, args.jobs, "auger-assumptions")
    if codes is None:
        return 130
    every = aa.docs(cfg, args.profile, args.shape)       # the table also shows variants finished by earlier calls
    results = {n: result_schema.load("auger", root / n / names.RESULT) for n, doc in every.items()
               if codes.get(n) == 0 or (n not in codes and folder.current(root / n, doc["physics_hash"]))}
    rows = pd.DataFrame(aa.table(cfg, args.profile, results))
    rows.to_csv(root / "assumptions.csv", index=False)
    print(rows.drop(columns="what").to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    failed = sorted(n for n, c in codes.items() if c != 0)
    print(f"auger-assumptions: {root / 'assumptions.csv'}" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


def cmd_crosscheck(cfg, args):
    from bench import crosscheck_runs as cr
    from postproc.validation import speeds
    root = layout.results_dir(args.profile) / "crosscheck"
    rpms = args.rpm or [float(r) for r in speeds(cfg)]
    docs = cr.docs(cfg, args.profile, args.shape, rpms, sorted(set(args.seeds)), parse_sets(args.set))
    try:
        with owned(root, "./study crosscheck"):
            yade, lig, failed = cr.run(cfg, root, docs, args.jobs or os.cpu_count() or 1,
                                       log=lambda m: print(m, flush=True))
    except KeyboardInterrupt:
        print("[crosscheck] interrupted: the runs in flight are stopped and not counted", file=sys.stderr)
        return 130
    summary = cr.compare(docs, yade, lig)
    write_json(root / "crosscheck.json", {"profile": args.profile, "shape": args.shape, "seeds": sorted(set(args.seeds)),
                                          "sets": args.set or [], "rpm": summary})
    print("\n".join(cr.lines(summary)))
    print(f"crosscheck: {root / 'crosscheck.json'}" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


def cmd_density(cfg, args):
    from doe import density
    target = args.target or cfg["kernel"]["loose_fill_bulk_density_kg_m3"]
    shapes = [args.shape] if args.shape else cfg["profiles"][args.profile]["shapes"]
    root = layout.results_dir(args.profile)
    try:
        with owned(root, "./study density"):
            density.adjust(cfg, args.profile, shapes, target, root, log=lambda m: print(m, flush=True))
    except KeyboardInterrupt:
        print("[density] interrupted: the fill in flight is stopped", file=sys.stderr)
        return 130
    return 0


def build_parser():
    from doe.cost import SEQUENTIAL_BUDGET
    ap = argparse.ArgumentParser(prog="study", description=__doc__)
    ap.add_argument("--config", help="config file (default: config/study.toml or $STUDY_CONFIG)")
    ap.add_argument("--results", help="results root (default: results/ or $STUDY_RESULTS)")
    sub = ap.add_subparsers(dest="cmd", required=True)

    def command(name, help, func):
        """A subcommand running `func` with the usual --profile option."""
        s = sub.add_parser(name, help=help)
        s.add_argument("--profile", default="quick", choices=names.PROFILES)
        s.set_defaults(func=func)
        return s

    command("check-config", "validate the whole config", cmd_check_config)

    s = sub.add_parser("clumps", help="clump templates: volume, mass, inertia, size vs Table 1")
    s.add_argument("--json", action="store_true")
    s.add_argument("--export", default=str(config.ROOT / "geometry" / "out"),
                   help="folder for the template meshes (STL, VTK); '' to skip")
    s.set_defaults(func=cmd_clumps)

    s = sub.add_parser("run-one", help="one YADE simulation into --out")
    s.add_argument("rig", choices=("drop", "roll", "slide", "bucket", "anchor", "auger"))
    s.add_argument("--shape", type=int)
    s.add_argument("--profile", default="quick", choices=names.PROFILES)
    s.add_argument("--set", action="append", metavar="KEY=VALUE", help="override one parameter (repeatable)")
    s.add_argument("--out", required=True, help="run folder (new, empty or an earlier run folder)")
    s.add_argument("--force", action="store_true", help="write into --out even if it is a non-empty folder of "
                   "something else")
    s.set_defaults(func=cmd_run_one)

    command("design", "seeded Latin hypercube -> design.csv and yade-batch tables", cmd_design)

    def backend_options(s):
        s.add_argument("--backend", default="local", choices=("local", "dask"))
        s.add_argument("--jobs", type=int, help="parallel runs (default: cores; Dask: local workers)")
        s.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 (default: a LocalCluster)")

    backend_options(command("run", "run the design (skips finished runs)", cmd_run))

    s = command("collect", "finished runs -> runs.csv, cost.csv", cmd_collect)
    s.add_argument("--allow-missing", action="store_true", help="write runs.csv even if runs are missing")

    command("analyze", "MSE, shape comparison, stepwise meta-models, desirability optimum", cmd_analyze)
    s = command("validate", "verification runs at the optimum and the auger at 250/450 rpm", cmd_validate)
    s.add_argument("--jobs", type=int, help="parallel runs (default: cores)")
    command("report", "headless HTML report with figures and paper-vs-ours tables", cmd_report)

    s = command("auger-assumptions", "the auger rig's assumptions one at a time at Table 2, both speeds",
                cmd_auger_assumptions)
    s.add_argument("--shape", type=int, default=2, help="kernel shape (default 2)")
    s.add_argument("--only", action="append", metavar="VARIANT",
                   help="run this variant only (repeatable; default all; the table shows every finished one)")
    s.add_argument("--rpm", type=float, action="append", help="speed [rpm] (repeatable; default: the validation's)")
    s.add_argument("--jobs", type=int, help="parallel runs (default: cores)")

    s = command("crosscheck", "the same auger in YADE and in LIGGGHTS 3.8, side by side", cmd_crosscheck)
    s.add_argument("rig", choices=("auger",))
    s.add_argument("--rpm", type=float, action="append", help="speed [rpm] (repeatable; default: the validation's)")
    s.add_argument("--set", action="append", metavar="KEY=VALUE", help="override one parameter (repeatable)")
    s.add_argument("--shape", type=int, default=2, help="kernel shape (default 2)")
    s.add_argument("--seeds", type=int, nargs="+", default=[1], help="seeds (default 1; two or more give the scatter)")
    s.add_argument("--jobs", type=int, help="parallel runs (default: cores)")

    s = command("density", "adjust the particle density so the loose fill reaches a bulk density", cmd_density)
    s.add_argument("--shape", type=int, help="one shape (default: the profile's shapes)")
    s.add_argument("--target", type=float, help="bulk density [kg/m3] (default kernel.loose_fill_bulk_density_kg_m3)")

    s = command("fill-bias", "does a shared fill bias the angles? corners of the bounds, shared vs own fill",
                cmd_fill_bias)
    s.add_argument("--shape", type=int, default=2, help="kernel shape (default 2)")
    s.add_argument("--seeds", type=int, nargs="+", default=[11, 12, 13], help="fill seeds (default 11 12 13)")
    s.add_argument("--jobs", type=int, help="parallel runs (default: cores)")

    s = command("rig-check", "low corner, Table 2, high corner on each calibration rig: does the angle rise "
                "as on the paper's rigs?", cmd_rig_check)
    s.add_argument("--shape", type=int, default=2, help="kernel shape (default 2)")
    s.add_argument("--seeds", type=int, nargs="+", default=[11, 12], help="seeds (default 11 12)")
    s.add_argument("--jobs", type=int, help="parallel runs (default: cores)")

    s = command("calibrate", "sequential calibration: Gaussian-process rounds aimed at the calibrated set",
                cmd_calibrate)
    s.add_argument("--shape", type=int, default=2, help="kernel shape (default 2)")
    s.add_argument("--budget", type=int, default=SEQUENTIAL_BUDGET, help="most design points, each run on both rigs "
                   f"(default {SEQUENTIAL_BUDGET})")
    s.add_argument("--batch", type=int, help="points per round (default: --jobs, else the cores; with --scheduler, "
                   "give the cluster's worker count)")
    s.add_argument("--init", type=int, default=8, help="points of the initial Latin hypercube (default 8)")
    s.add_argument("--check", type=int, default=0, help="after the last round, run this many points drawn from the "
                   "calibrated set on both rigs (fresh seeds) and count those matching the lab (default 0)")
    backend_options(s)
    multifidelity.add_options(s)

    s = sub.add_parser("bench", help="benchmark: throughput vs bare YADE and LIGGGHTS, cost of the paper design")
    s.add_argument("--steps", type=int, default=2000, help="timed steps per phase (default 2000)")
    s.add_argument("--profile", default="paper", choices=names.PROFILES,
                   help="rig scale of the bed (default paper; smaller ones only to try the command)")
    s.set_defaults(func=cmd_bench)
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.config:
        os.environ["STUDY_CONFIG"] = str(Path(args.config).resolve())
    if args.results:
        os.environ["STUDY_RESULTS"] = str(Path(args.results).resolve())
    from core.result_schema import BadResult
    from runs.launch import RunFailed
    from runs.lock import LockHeld
    try:
        cfg = config.load()
        return args.func(cfg, args)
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
