"""Paper Table 4 laid out from pile runs (yade_scripts/pile.py): per parameter set, auger speed and
pile mass, the lab angle ([lab] pile_aor_deg), the paper's DEM ([paper_dem] pile_aor_deg), ours
(mean over the runs' seeds, each the silhouette angle as poured), the seed sd (2 runs or more), the
relative errors against the lab, and whether every run's pile was a heap (measure.angles).

Runs: every folder under `folder` (default table4/ of the study's reference folder, where finished and
checkpointed pile runs are committed) holding a params.json of rig "pile" and a sound result.json, or,
unfinished, its kept checkpoint.npz (the piles it measured so far: a 40 kg pour spans several sessions),
of the study's material (core.reference.usable). A run's speed is its stream's (the auger run that recorded
it); its parameter set, the corn-corn and corn-plate friction it was run with. Each cell gives the CPU
time the pour had taken when it reached that mass (the pile record's cpu_s_total, where it has one).
"""
import json
from pathlib import Path

import numpy as np

from core import layout, names, reference, result_schema
from core.jsonio import read_json
from measure import angles
from physics import stream
from postproc.html import para, table
from postproc.report_data import Missing, particles

SET_KEYS = ("cc_stat", "cc_roll", "cp_stat", "cp_roll")     # what sets a pile apart besides its speed and seed


def set_label(params):
    """The parameter set of a pile run as Table 4 labels it (SET_KEYS)."""
    return ", ".join(f"{k} {params[k]:g}" for k in SET_KEYS)


def table4_dir(cfg):
    """The committed pile runs' folder: table4/ of the study's reference folder."""
    return layout.reference_dir(cfg) / layout.TABLE4


def pile_run_dirs(cfg, folder=None):
    """The folders under `folder` (default table4_dir) of pile runs of the study's material, finished (result.json)
    or kept with their checkpoint, sorted by path."""
    found = sorted({p.parent for name in (names.RESULT, names.CHECKPOINT_NPZ)
                    for p in Path(folder or table4_dir(cfg)).glob(f"**/{name}")
                    if (p.parent / names.PARAMS).is_file() and read_json(p.parent / names.PARAMS).get("rig") == "pile"})
    return reference.usable(cfg, found)


def pile_run(run):
    """(params, result) of a pile run folder: its result.json, or unfinished its piles so far (measured_so_far)."""
    if (run / names.RESULT).is_file():
        return read_json(run / names.PARAMS)["params"], result_schema.load("pile", run / names.RESULT)
    return measured_so_far(run)


def pile_runs(cfg, folder=None):
    """[(params, result)] of the pile runs under `folder` (pile_run_dirs)."""
    return [pile_run(d) for d in pile_run_dirs(cfg, folder)]


def silhouettes(cfg, folder=None):
    """The measured piles of the runs under `folder` (pile_run_dirs) at the lab's masses whose snapshot is there
    (pile_<mass>.npz or .vtk): [dict(set, rpm, mass_kg, seed, aor_deg, lab_deg, paper_dem_deg, sides)], sides the
    four side silhouettes and their flank fits as measure.angles.pile_silhouette gives them (floor: the
    lowest sphere bottom, which lies on the plate), sorted by speed, mass and seed."""
    lab, paper = cfg["lab"]["pile_aor_deg"], cfg["paper_dem"]["pile_aor_deg"]
    masses = [f"{m:.6g}" for m in cfg["rigs"]["auger"]["pile_masses_kg"]]
    out = []
    for run in pile_run_dirs(cfg, folder):
        params, result = pile_run(run)
        rpm = result.get("stream_rpm")
        speed = next((s for s in lab if rpm is not None and float(s) == float(rpm)), None)
        for mass, pile in result["piles"].items():
            snap = next((f for f in (run / Path(pile["file"]).with_suffix(".npz").name, run / pile["file"])
                         if f.is_file()), None)
            if speed is None or mass not in masses or snap is None:
                continue
            c, r = particles(snap)
            i = masses.index(mass)
            out.append(dict(set=set_label(params), rpm=speed, mass_kg=float(mass), seed=params["seed"],
                            aor_deg=pile["aor_deg"],
                            lab_deg=lab[speed][i], paper_dem_deg=paper[speed][i],
                            sides=angles.pile_silhouette(c, r, floor=float(np.min(c[:, 2] - r)))["fits"]))
    return sorted(out, key=lambda p: (float(p["rpm"]), p["mass_kg"], p["seed"]))


def measured_so_far(run):
    """(params, partial result) of an unfinished pile run kept with its checkpoint: its piles so far, "unfinished",
    and its stream's speed, read from the stream record at its stream_file or, as doe.committed.run_key matches it,
    by that file's folder and name beside the run's folder (None if neither is there)."""
    params = read_json(run / names.PARAMS)["params"]
    with np.load(run / names.CHECKPOINT_NPZ) as data:
        piles = json.loads(str(data["book"]))["piles"]
    given = Path(params["stream_file"])
    path = next((p for p in (given, run.parent / Path(*given.parts[-2:])) if p.is_file()), None)
    return params, {"piles": piles, "stream_rpm": stream.load(path)["params"].get("rpm") if path else None,
                    "unfinished": True}


def layout_rows(cfg, runs):
    """Table 4 rows (dicts) of `runs` [(params, result)] at the lab's masses (rigs.auger.pile_masses_kg)."""
    lab, paper = cfg["lab"]["pile_aor_deg"], cfg["paper_dem"]["pile_aor_deg"]
    masses = cfg["rigs"]["auger"]["pile_masses_kg"]
    sets = sorted({tuple(p[k] for k in SET_KEYS) for p, _ in runs})
    rows = []
    for values in sets:
        label = set_label(dict(zip(SET_KEYS, values)))
        for rpm in sorted(lab, key=float):
            group = [r for p, r in runs if tuple(p[k] for k in SET_KEYS) == values
                     and r.get("stream_rpm") is not None and float(r["stream_rpm"]) == float(rpm)]
            for i, m in enumerate(masses):
                piles = [r["piles"][f"{m:.6g}"] for r in group if f"{m:.6g}" in r["piles"]]
                ours = [p["aor_deg"] for p in piles]
                cpu = [p["cpu_s_total"] for p in piles if "cpu_s_total" in p]
                mean = float(np.mean(ours)) if ours else None
                rows.append({"set": label, "rpm": rpm, "mass_kg": m, "lab_deg": lab[rpm][i], "paper_dem_deg": paper[rpm][i],
                             "ours_deg": mean, "seed_sd_deg": float(np.std(ours, ddof=1)) if len(ours) > 1 else None,
                             "n_runs": len(ours), "heap": all(p["heap"] for p in piles) if piles else None,
                             "cpu_h": float(np.mean(cpu)) / 3600 if cpu else None,
                             "rel_err_pct": None if mean is None else 100 * (mean - lab[rpm][i]) / lab[rpm][i],
                             "paper_rel_err_pct": 100 * (paper[rpm][i] - lab[rpm][i]) / lab[rpm][i]})
    return rows


def section(study, folder=None):
    """The report section: Table 4 from the pile runs under `folder` (default table4_dir); Missing when
    there are none."""
    folder = folder or table4_dir(study.cfg)
    runs = pile_runs(study.cfg, folder)
    if not runs:
        raise Missing(f"no pile runs under {folder}")
    rows = layout_rows(study.cfg, runs)
    cols = ("set", "rpm", "mass_kg", "lab_deg", "paper_dem_deg", "ours_deg", "seed_sd_deg", "n_runs", "rel_err_pct",
            "paper_rel_err_pct")
    body = [tuple(r[c] for c in cols) + ({True: "yes", False: "NO", None: "n/a"}[r["heap"]], r["cpu_h"]) for r in rows]
    unfinished = sum(bool(r.get("unfinished")) for _, r in runs)
    return (para(f"{len(runs)} pile runs under {folder}"
                 + (f" ({unfinished} unfinished: their piles so far, from the kept checkpoint)" * bool(unfinished))
                 + ": the recorded auger stream replayed onto the steel plate (yade_scripts/pile.py), each pile "
                 "measured as poured at its mass; the angle is the mean of the four side silhouettes "
                 "(measure.angles.pile_silhouette). CPU h: the pour's CPU time when it reached that mass (summed over "
                 "YADE's threads).")
            + table(["Parameter set", "Auger speed (rpm)", "Pile mass (kg)", "Test", "Paper DEM", "Ours", "Seed sd",
                     "Runs", "Our rel. error (%)", "Paper DEM rel. error (%)", "Heap", "CPU h"], body,
                    "Angle of repose (deg) of corn discharged from the auger onto the steel plate, as paper Table 4"))
