"""./study: one command line for the whole study (`./study -h` lists the steps)."""
import argparse
import json
import os
import sys
from pathlib import Path

from studylib import config
from studylib.schema import ConfigError

EXIT_BAD_INPUT = 2


def cmd_check_config(cfg, args):
    prof = cfg["profiles"][args.profile]
    print(f"config OK: {cfg['_path']} (sha256 {cfg['_hash']})")
    print(f"profile {args.profile}: {prof['description']}; shapes {prof['shapes']}, {prof['doe_points']} design points")
    for rig in ("bucket", "anchor", "auger"):
        notes = config.scale_notes(cfg, rig, args.profile)
        if notes:
            print(f"  {rig} scaled: " + ", ".join(f"{k} {a} -> {b}" for k, (a, b) in notes.items()))
    return 0


def cmd_clumps(cfg, args):
    from yade_scripts import clumps
    from geometry import export, meshes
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
    from studylib.params import parse_value
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError("--set", item, "key=value")
        out[key.strip()] = parse_value(value)
    return out


def cmd_run_one(cfg, args):
    from studylib import runio
    from studylib.runone import run_one
    explicit = parse_sets(args.set)
    explicit["profile"] = args.profile
    if args.shape is not None:
        explicit["shape"] = args.shape
    rc = run_one(cfg, args.rig, explicit, args.out, timeout=cfg["runner"]["run_timeout_s"])
    out = Path(args.out)
    if rc != 0 or not runio.is_finished(out):
        print(f"run-one {args.rig} FAILED (exit {rc}); log: {out / 'log.txt'}", file=sys.stderr)
        tail = (out / "log.txt").read_text().splitlines()[-15:] if (out / "log.txt").exists() else []
        print("\n".join(tail), file=sys.stderr)
        return rc or 1
    res = runio.read_json(out / "result.json")
    print(json.dumps({k: v for k, v in res.items() if not isinstance(v, (list, dict))}, indent=1))
    return 0


def build_parser():
    ap = argparse.ArgumentParser(prog="study", description=__doc__)
    ap.add_argument("--config", help="config file (default: config/study.toml or $STUDY_CONFIG)")
    sub = ap.add_subparsers(dest="cmd", required=True)

    s = sub.add_parser("check-config", help="validate the whole config")
    s.add_argument("--profile", default="quick", choices=config.PROFILES)
    s.set_defaults(func=cmd_check_config)

    s = sub.add_parser("clumps", help="clump templates: volume, mass, inertia, size vs Table 1")
    s.add_argument("--json", action="store_true")
    s.add_argument("--export", default=str(config.ROOT / "geometry" / "out"),
                   help="folder for the template meshes (STL, VTK); '' to skip")
    s.set_defaults(func=cmd_clumps)

    s = sub.add_parser("run-one", help="one YADE simulation into --out")
    s.add_argument("rig", choices=("drop", "roll", "slide", "bucket", "anchor", "auger"))
    s.add_argument("--shape", type=int)
    s.add_argument("--profile", default="quick", choices=config.PROFILES)
    s.add_argument("--set", action="append", metavar="KEY=VALUE", help="override one parameter (repeatable)")
    s.add_argument("--out", required=True, help="run folder")
    s.set_defaults(func=cmd_run_one)
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.config:
        os.environ["STUDY_CONFIG"] = str(Path(args.config).resolve())
    try:
        cfg = config.load()
        return args.func(cfg, args)
    except ConfigError as e:
        print(f"study {args.cmd}: bad input: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
