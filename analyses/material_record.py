"""Record the material of the runs kept in the study's reference folder that have no record yet (core.reference):
material.json beside each params.json, with the hash of the config the run was made with (core.reference.made_with:
the study's, or the study's with the values the run recorded where they differ, named in its made_with); beside each
result.json without a params.json but with the run's params and physics hash (a LIGGGHTS twin), the study's hash when
that physics hash is the one the study gives those params now; and beside a campaign's calibrate.json, the hash its
runs share. Writes the folders it recorded, their hash and differences to --out.

    python3 -m analyses.material_record [--config PATH] [--out FILE] [--force] [--folder DIR]

--folder: another folder of kept runs (a --campaign outside the reference folder; default the reference folder).
"""
from pathlib import Path

from analyses.common import main_of
from core import layout, names, reference
from core.jsonio import read_json
from core.params import material_hash, physics_hash, setup

OUT = "material_record.txt"


def made_with(cfg, folder):
    """(hash, differences) of a run folder (module doc), or None when it cannot be told."""
    if (folder / names.PARAMS).is_file():
        return reference.made_with(cfg, read_json(folder / names.PARAMS))
    result = read_json(folder / names.RESULT)
    if {"params", "physics_hash"} <= set(result):
        rig = "auger"   # the LIGGGHTS twins mirror the auger (bench.crosscheck)
        if physics_hash(result["params"], setup(cfg, rig, result["params"])) == result["physics_hash"]:
            return material_hash(cfg), []
    return None


def record_all(cfg, top, force=False):
    """Record every run folder under `top` (module doc) lacking material.json (all with `force`), then
    every folder holding a calibrate.json whose runs share one hash; [(folder, hash or None, differences)]."""
    done = []
    for path in sorted({*Path(top).rglob(names.PARAMS), *Path(top).rglob(names.RESULT)}):
        folder = path.parent
        if folder in {f for f, _, _ in done} or (reference.recorded(folder) and not force):
            continue
        found = made_with(cfg, folder)
        if found:
            reference.record(folder, found[0], found[1])
        done.append((folder, *(found or (None, []))))
    for path in sorted(Path(top).rglob("calibrate.json")):
        hashes = {reference.recorded(d) for d in path.parent.iterdir() if d.is_dir()} - {None}
        if len(hashes) == 1 and (force or not reference.recorded(path.parent)):
            reference.record(path.parent, hashes.pop())
            done.append((path.parent, reference.recorded(path.parent), []))
    return done


def report(cfg, folder=None, force=False):
    """Record the runs under `folder` (default the reference folder; record_all); the analysis' text."""
    top = Path(folder).resolve() if folder else layout.reference_dir(cfg)
    lines = [f"study material {material_hash(cfg)}; {top}"]
    for done, digest, differences in record_all(cfg, top, force):
        lines.append(f"{done.relative_to(top)}: {digest or 'NOT RECORDED (made with what cannot be told)'}"
                     + "".join(f"; {d}" for d in differences))
    return "\n".join(lines)


main = main_of("analyses.material_record", __doc__, OUT, lambda cfg, args: report(cfg, args.folder, args.force),
               [("--force", "record again the folders that have a record")],
               [("--folder", "a folder of kept runs (default the reference folder)")])


if __name__ == "__main__":
    main()
