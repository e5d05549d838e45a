"""Are a results folder's derived files made from the files there now? A step that reads them
(./study report, validate) refuses stale ones: core.provenance.Stale names the step to run again.

- cost.csv: cost.made_from.json holds the sha256 of the runs.csv collect wrote with it.
- analysis/: analysis/made_from.json, the sha256 of the runs.csv analysed.
- validation/: validation.json's shape and optimum, the parameter point its runs were made at,
  must be analysis/optimum.json's.
- calibrate/: calibrate.json's made_from, the sha256 of the runs.csv it compared with and of the
  rounds.csv written with it.
"""
from pathlib import Path

import numpy as np

from core import layout, provenance
from core.jsonio import read_json


def _read(path):
    return read_json(path) if Path(path).is_file() else None


def _raise(message):
    if message:
        raise provenance.Stale(message)


def check_analysis(root):
    """Stale unless analysis/ (when there) was made from the runs.csv of now."""
    folder = Path(root) / layout.ANALYSIS
    if folder.is_dir():
        _raise(provenance.stale(_read(folder / provenance.RECORD), root, "analysis/", "analyze"))


def check_validation(root):
    """Stale unless validation/validation.json (when there) was made at analysis/optimum.json's point."""
    v = _read(Path(root) / layout.VALIDATION / "validation.json")
    if v is None:
        return
    o = _read(Path(root) / layout.ANALYSIS / "optimum.json")
    same = o is not None and o["best_shape"] == v["shape"] and set(o["optimum"]) == set(v["optimum"]) and \
        np.allclose([o["optimum"][f] for f in v["optimum"]], list(v["optimum"].values()), rtol=0, atol=1e-12)
    if not same:
        _raise("validation/ was made at another parameter point than analysis/optimum.json: run ./study validate")


def check_report_inputs(root):
    """Every check above, in the order of the pipeline (the first stale step is named)."""
    root = Path(root)
    _raise(provenance.stale(_read(root / layout.COST_RECORD), root, layout.COST_CSV, "collect"))
    check_analysis(root)
    check_validation(root)
    cal = _read(root / layout.CALIBRATE / "calibrate.json")
    if cal is not None:
        _raise(provenance.stale(cal.get("made_from"), root, "calibrate/", f"calibrate --shape {cal['shape']}"))
