"""The report's inputs: a results folder's files (runs.csv, analysis/*, validation/*, run
folders) parsed once, and the few values read from run folders."""
from pathlib import Path

import meshio
import numpy as np
import pandas as pd

from core import layout, names
from core.jsonio import read_json
from measure import angles
from postproc import analysis, budget
from postproc.html import fmt

FILES = {"runs": "runs_csv", "cost": "cost_csv", "design": "design_csv", "errors": "mse_csv", "shapes": "shapes_csv",
         "profiles": "profiles_csv", "metamodels": "metamodels_json", "optimum": "optimum_json",
         "validation": "validation_json", "calibration": "calibration_json", "cost_estimate": "cost_estimate",
         "rig_check": "rig_check_json", "assumptions": "assumptions_csv", "crosscheck": "crosscheck_json",
         "calibrate": "calibrate_json", "rounds": "rounds_csv", "point": "point_json"}   # {name: layout.Paths property}
TABLES = ("calibrated_set", "surrogates", "sobol", "pareto")      # analysis/<name>.csv (layout.Paths.analysis_csv)

class Missing(Exception):
    """Input files of a report part are absent; the message names them."""

def read_file(path):
    """DataFrame (.csv) or dict (.json) from path; None if the file is absent."""
    if not path.is_file():
        return None
    return pd.read_csv(path) if path.suffix == ".csv" else read_json(path)

class ReportInputs:
    """A results folder (root = results/<profile>, its layout.Paths `paths`), its parsed FILES and
    TABLES (`files`) and the config."""

    def __init__(self, cfg, root):
        self.cfg, self.paths = cfg, layout.Paths(Path(root))
        self.root, self.profile = self.paths.root, self.paths.root.name
        if self.profile not in cfg["profiles"]:
            raise ValueError(f"{self.root}: folder name {self.profile!r} is not a profile of the config")
        self.where = {**{n: getattr(self.paths, p) for n, p in FILES.items()},
                      **{n: self.paths.analysis_csv(n) for n in TABLES}}
        self.files = {name: read_file(path) for name, path in self.where.items()}
        if self.files["runs"] is None:
            raise FileNotFoundError(f"{self.where['runs']} not found: run and collect the DOE first")

    def need(self, name):
        """The parsed file `name` of FILES or TABLES; raises Missing if it is absent."""
        if self.files[name] is None:
            raise Missing("validation not run" if name == "validation"
                          else f"{self.where[name].relative_to(self.root)} not found")
        return self.files[name]

    def run_file(self, entry, name):
        """Path of file `name` in the run folder of a validation.json entry; raises Missing if absent."""
        path = self.root / entry["run_dir"] / name
        if not path.is_file():
            raise Missing(f"{path.relative_to(self.root)} not found")
        return path

def attempt(fn, *args):
    """fn(*args), or the Missing exception raised when its input files are absent."""
    try:
        return fn(*args)
    except Missing as e:
        return e

def shape_scales(cfg):
    """{test: (error scale, label)} of the shape rule, for Fig. 8's reference lines."""
    _, scale = analysis.shape_rule(cfg)
    return {"bucket": (scale["bucket"], f"lab mean height band {scale['bucket']:g} mm"),
            "anchor": (scale["anchor"], f"lab AOR sd {scale['anchor']:g}°")}

def provenance(study):
    """{run_id, versions} of the first finished run (the YADE process's versions, result.json),
    and the config hashes of all runs (params.json)."""
    first, hashes = None, set()
    for row in study.files["runs"].to_dict("records"):
        run = layout.run_dir(study.root, row)
        if (run / names.PARAMS).is_file() and (run / names.RESULT).is_file():
            hashes.add(read_json(run / names.PARAMS)["config_hash"])
            first = first or {"run_id": row["run_id"], "versions": read_json(run / names.RESULT).get("versions", {})}
    return {**(first or {"run_id": None, "versions": {}}), "config_hashes": sorted(hashes)}

def cpu_hours(study):
    """{doe: CPU h of runs.csv, validation: CPU h of the validation runs' result.json that are not rows
    of runs.csv (a sequential profile's verification is its set check's runs), n_validation}."""
    v, runs = study.files["validation"], study.files["runs"]
    counted = {layout.run_dir(study.root, r) for r in runs.to_dict("records")}
    entries = [*v["verification"].values(), *v["auger"].values()] if v else []
    results = [study.root / e["run_dir"] / names.RESULT for e in entries if study.root / e["run_dir"] not in counted]
    found = [read_json(p)["cpu_s"] / 3600.0 for p in results if p.is_file()]
    return {"doe": float(runs["cpu_h"].sum()), "validation": float(sum(found)), "n_validation": len(found)}


def wall_seconds(*logs):
    """Wall time [s] of the ./run_all.sh invocations in the wall logs `logs` (results/<profile>/logs/wall.log
    and the copy the kept runs carry, doe.keeper; each line once): per invocation its last logged event (a
    step's end or a kept run) minus its start, summed; None without any log."""
    lines = budget.read_lines(*logs)
    return float(sum(budget.spans_of(lines).values())) if lines else None


def cost(study, cpu):
    """summary.json's cost: {cpu_s (the runs the report counts, as recorded; failed attempts are not
    recorded), wall_s (as wall_seconds: the invocations summed), runs, budget (postproc.budget.at_reference;
    None for a profile without a budget), note}; cpu: cpu_hours(study)."""
    limit = study.cfg["profiles"][study.profile].get("budget")
    lines = budget.read_lines(study.paths.wall_log, layout.kept_wall_log(study.cfg, study.profile))
    spans = budget.spans_of(lines)
    return {"cpu_s": 3600.0 * (cpu["doe"] + cpu["validation"]), "wall_s": float(sum(spans.values())) if lines else None,
            "runs": len(study.files["runs"]) + cpu["n_validation"],
            "budget": budget.at_reference(spans, budget.reference_cpu(lines), limit) if limit else None,
            "note": "cpu_s sums result.json cpu_s of runs.csv and the validation runs (runs reused from an earlier "
                    "invocation as they were recorded; failed attempts excluded); wall_s sums the ./run_all.sh "
                    "invocations that made them (logs/wall.log and the kept runs' copy), each up to its last finished step "
                    "or kept run"}

def particles(path):
    """(centres [m] (n, 3), radii [m]) of a particle snapshot: a VTK point cloud with point_data 'radius', or
    its compact .npz (doe.committed.compact_particles)."""
    if Path(path).suffix == ".npz":
        with np.load(path) as z:
            return z["centres"].astype(float), z["radii"].astype(float)
    mesh = meshio.read(path)
    return np.asarray(mesh.points, float), np.asarray(mesh.point_data["radius"], float)

def run_particles(study, entry):
    """(centres [m] (n, 3), radii [m]) of the final snapshot of the run of a validation.json entry: its
    particles.vtk, else the particles.npz of a run copied from the kept runs (doe.committed); Missing if neither."""
    npz = study.root / entry["run_dir"] / names.PARTICLES_NPZ
    if npz.is_file() and not (study.root / entry["run_dir"] / names.SNAPSHOT).is_file():
        return particles(npz)
    return particles(study.run_file(entry, names.SNAPSHOT))


def pile_curves(study, entry):
    """{label: (radius_mm, height_mm)} per pile snapshot of one auger run; the plate top is the
    lowest sphere bottom, the axis the mass-weighted centroid (measure.angles.pile_angle).
    Pile masses are matched as numbers."""
    ours, lab = ({float(k): a for k, a in entry[key].items()} for key in ("pile_aor_deg", "lab_pile_aor_deg"))
    curves = {}
    for mass, name in read_json(study.run_file(entry, names.RESULT))["pile_snapshots"].items():
        c, r = particles(study.run_file(entry, name))
        fit = angles.pile_angle(c, r, floor=float(np.min(c[:, 2] - r)))["fit"]
        m = float(mass)
        label = f"{fmt(m)} kg: ours {fmt(ours.get(m), '.1f')}°, lab {fmt(lab.get(m), '.1f')}°"
        curves[label] = (fit["s"] * 1e3, fit["h"] * 1e3)
    return curves
