"""Where a study's files live: results/<profile>/ and its sub-folders (one definition)."""
import os
from pathlib import Path

from core.config import ROOT

RUNS = "runs"                # one folder per design run: runs/<run_id>/
BATCH = "batch"              # yade-batch tables (batch/fills: shared fills)
FILLS = "fills"
ANALYSIS = "analysis"
VALIDATION = "validation"
REPORT = "report"
CALIBRATE = "calibrate"      # ./study calibrate: its batch/, runs/, rounds.csv, calibrate.json
LOGS = "logs"
RUNS_CSV = "runs.csv"
DESIGN_CSV = "design.csv"
COST_CSV = "cost.csv"
COST_RECORD = "cost.made_from.json"  # {"runs.csv": sha256} of the runs.csv cost.csv was made from (core.provenance)
COST_ESTIMATE = "cost_estimate.json"   # ./study design's estimate, the paper-scale calibration both ways
REFERENCE_DIR = ROOT / "reference"   # tracked paper-size reference runs, <rig>_<point>_s<shape>/ (reference/README.md)


def results_dir(profile):
    """results/<profile>, or $STUDY_RESULTS/<profile> (tests and users who keep results elsewhere)."""
    return Path(os.environ.get("STUDY_RESULTS") or ROOT / "results") / profile
