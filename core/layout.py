"""Where a study's files live: results/<profile>/ and its sub-folders (one definition)."""
import os
from pathlib import Path

from core.config import ROOT
from core.schema import ConfigError

RUNS = "runs"                # one folder per design run: runs/<run_id>/
BATCH = "batch"              # yade-batch tables (batch/fills: shared fills)
FILLS = "fills"
ANALYSIS = "analysis"
VALIDATION = "validation"
POINT = "point.json"         # validation/point.json: the point ./study validate ran at (shape, point, rule, set)
EXPORT = "export"            # ./study export: the calibrated material for other DEM codes
REPORT = "report"
CALIBRATE = "calibrate"      # ./study calibrate: its batch/, runs/, rounds.csv, calibrate.json
LOGS = "logs"
RUNS_CSV = "runs.csv"
DESIGN_CSV = "design.csv"
COST_CSV = "cost.csv"
COST_RECORD = "cost.made_from.json"  # {"runs.csv": sha256} of the runs.csv cost.csv was made from (core.provenance)
COST_ESTIMATE = "cost_estimate.json"   # ./study design's estimate, the paper-scale calibration both ways


def reference_dir(cfg):
    """The study's folder of runs kept in the repository ([study] reference_dir, relative to the project
    folder; reference/README.md): its runs count only with the study's material (core.reference)."""
    return ROOT / cfg["study"]["reference_dir"]


def run_dir(top, row):
    """The run folder of a runs.csv row {run_id[, run_dir]}: its run_dir (relative to the results folder
    `top`: runs/<id> for the design's runs, calibrate/runs/<id> for ./study calibrate's), else runs/<run_id>."""
    rel = row.get("run_dir")
    return Path(top) / (rel if isinstance(rel, str) and rel else f"{RUNS}/{row['run_id']}")


def tables_dir(cfg, profile):
    """The folder whose batch/ tables hold the runs a profile's analysis counts: results/<profile>/calibrate
    for a profile calibrating sequentially ([profiles.P] calibration) once ./study calibrate wrote its tables,
    else results/<profile> (the Latin hypercube of ./study design, which any profile may run)."""
    top = results_dir(profile)
    sequential = cfg["profiles"][profile]["calibration"] == "sequential"
    return top / CALIBRATE if sequential and (top / CALIBRATE / BATCH).is_dir() else top


def results_dir(profile):
    """results/<profile>, or $STUDY_RESULTS/<profile> (tests and users who keep results elsewhere)."""
    return Path(os.environ.get("STUDY_RESULTS") or ROOT / "results") / profile


def check_paths(out=None):
    """ConfigError naming the first path the YADE children cannot use: the project folder, the
    results root and `out` (run-one's --out) must be printable ASCII, since YADE's table reader
    decodes ASCII only (UnicodeDecodeError on a run folder named in a table). Spaces are allowed."""
    results = Path(os.environ.get("STUDY_RESULTS") or ROOT / "results")
    for key, path in (("project folder", ROOT), ("--results (or $STUDY_RESULTS)", results), ("--out", out)):
        if path is not None and not (str(path).isascii() and str(path).isprintable()):
            raise ConfigError(key, str(path), "a path of printable ASCII characters (YADE's table reader "
                              "reads nothing else; spaces are fine)")
