"""`./study export`: the calibrated material of a profile (the point ./study validate ran at) as a
YADE script fragment, a LIGGGHTS include file, an EDEM table, CSV or JSON (export/)."""
import os
import sys
from pathlib import Path

from export import FORMATS, render


def cmd_export(study, args):
    from export import material
    cfg, paths = study.config, study.paths
    point = material.read_point(cfg, paths.point_json)   # bad input stops here
    if point["config_hash"] != cfg["_hash"]:
        print(f"export: the point was chosen with config {point['config_hash']}, this config is {cfg['_hash']}: "
              "the pairs, materials and template are this config's", file=sys.stderr)
    text = render(args.format, material.build(study, point))
    out = Path(args.out) if args.out else paths.export / FORMATS[args.format][2]
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    print(f"export: {args.format} -> {out}")
    return 0


def add_commands(sub, command):
    """The export subcommand."""
    s = command("export", "the calibrated material for YADE, LIGGGHTS, EDEM, or as CSV / JSON", cmd_export)
    s.add_argument("--format", default="json", choices=tuple(FORMATS), help="output format (default json)")
    s.add_argument("--out", help="file to write (default results/<profile>/export/<material file of the format>)")
