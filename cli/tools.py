"""The tools' commands: clumps, run-one, density, bench."""
import json
import sys
from pathlib import Path

from core import config, names
from core.jsonio import read_json
from core.schema import ConfigError
from cli.common import check_threads, owned, parse_sets, sets_option, shape_option, threads_option

def cmd_clumps(study, args):
    cfg = study.config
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

def cmd_run_one(study, args):
    cfg = study.config
    from core.params import child_input
    from runs import folder, procs
    from runs.launch import run_one
    from runs.watch import Limits
    check_threads(args)
    out = folder.check_out(args.out, args.force)
    explicit = parse_sets(args.set)
    explicit["profile"] = args.profile
    if args.shape is not None:
        explicit["shape"] = args.shape
    for key, what in (("fill_file", "the fill.npz of a save_fill=1 run"),
                      ("stream_file", "the stream.npz of an auger run with keep_pile=stream")):
        if explicit.get(key):                      # the run's folder is its working directory
            explicit[key] = str(Path(str(explicit[key])).resolve())
            if not Path(explicit[key]).is_file():
                raise ConfigError(key, explicit[key], what)
    doc = child_input(cfg, args.rig, explicit, out.name)          # a bad parameter stops here, nothing written
    with procs.Children(out):
        rc = run_one(doc, out, Limits.of(cfg), threads=args.threads)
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

def cmd_density(study, args):
    cfg = study.config
    from doe import density
    target = args.target or cfg["kernel"]["loose_fill_bulk_density_kg_m3"]
    shapes = [args.shape] if args.shape else cfg["profiles"][args.profile]["shapes"]
    with owned(study.paths.root, "./study density"):
        density.adjust(study, shapes, target, log=lambda m: print(m, flush=True))
    return 0

def cmd_bench(study, args):
    cfg = study.config
    from bench import rates as bench
    out = study.paths.bench
    print(f"bench: {args.profile}-scale 2-sphere bucket, {args.steps} steps settled + {args.steps} discharging "
          f"(the fill comes first: minutes at paper scale) -> {out}", flush=True)
    r = bench.run_bench(study, args.steps, cfg["runner"]["run_timeout_s"])
    rate = r["sphere_steps_per_s_core"]
    print(f"ours      {rate['settled']:.3g} sphere-steps/s/core settled, {rate['discharge']:.3g} discharging "
          f"({r['bed']['spheres']} spheres, dt {r['bed']['dt_s']:.3g} s, doe.fill = {r['fill']})")
    print(f"bare YADE {r['bare_yade_sphere_steps_per_s_core']:.3g} -> overhead ratio {r['overhead_ratio']:.3f} "
          f"(1.0 = none; the same saved bed, each in a fresh process)")
    sp = r["fresh_process_speedup"]
    print(f"          the bed reloaded in a fresh process vs in the process that poured it: {sp['settled']:.2f}x "
          f"settled, {sp['discharge']:.2f}x discharging; CPU s of the fill: "
          + ", ".join(f"{k} {v:.0f}" for k, v in r["fill_cpu_s_by_start"].items()))
    th = r["threads_speedup"]
    if th:
        print(f"threads   the same bed on {th['threads']} of YADE's threads: wall time / "
              f"{th['wall_speedup']['settled']:.2f} settled, / {th['wall_speedup']['discharge']:.2f} discharging, "
              f"CPU x {th['cpu_ratio']['settled']:.2f} / x {th['cpu_ratio']['discharge']:.2f} (run-one --threads)")
    if r["liggghts_sphere_steps_per_s_core"]:
        print(f"LIGGGHTS  {r['liggghts_sphere_steps_per_s_core']:.3g} -> YADE/LIGGGHTS {r['yade_over_liggghts']:.3f}")
    else:
        print(f"LIGGGHTS  {r['liggghts']}")
    for test, per in r["core_h_per_run"].items():
        print(f"{test}: " + ", ".join(f"{s}-sphere {h:.3f} core-h ({r['core_h_source'][f'{test}_{s}']})"
                                      for s, h in per.items()))
    print(f"paper design: {r['paper_design_core_h']:.0f} core-h = {r['paper_design_h_on_2_cores']:.0f} h on 2 cores, "
          f"{r['paper_design_h_on_64_cores']:.1f} h on 64 -> {study.paths.bench_json}")
    return 0


def add_commands(sub, command):
    s = command("clumps", "clump templates: volume, mass, inertia, size vs Table 1", cmd_clumps, profile=None)
    s.add_argument("--json", action="store_true")
    s.add_argument("--export", default=str(config.ROOT / "geometry" / "out"),
                   help="folder for the template meshes (STL, VTK); '' to skip")
    s = command("run-one", "one YADE simulation into --out", cmd_run_one, interrupted="the YADE run was stopped")
    s.add_argument("rig", choices=names.RIGS)
    shape_option(s, None, "kernel shape (default: the rig's)")
    sets_option(s)
    s.add_argument("--out", required=True, help="run folder (new, empty or an earlier run folder)")
    s.add_argument("--force", action="store_true", help="write into --out even if it is a non-empty folder of "
                   "something else")
    threads_option(s, "YADE's OpenMP threads for this run (default 1): a long run's wall time falls, its CPU does not")
    s = command("density", "adjust the particle density so the loose fill reaches a bulk density", cmd_density,
                interrupted="the fill in flight is stopped")
    shape_option(s, None, "one shape (default: the profile's shapes)")
    s.add_argument("--target", type=float, help="bulk density [kg/m3] (default kernel.loose_fill_bulk_density_kg_m3)")
    s = command("bench", "benchmark: throughput vs bare YADE and LIGGGHTS, cost of the paper design", cmd_bench,
                profile="paper")
    s.add_argument("--steps", type=int, default=2000, help="timed steps per phase (default 2000)")
