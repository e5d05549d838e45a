"""Are a results folder's derived files made from the files there now? A step that reads them
(./study report, validate) refuses stale ones: core.provenance.Stale names the step to run again.

- cost.csv: cost.made_from.json holds the sha256 of the runs.csv collect wrote with it.
- analysis/: analysis/made_from.json, the sha256 of the runs.csv analysed.
- calibrate/: calibrate.json's made_from, the sha256 of the rounds.csv written with it and of
  the runs.csv it compared with (versus_lhs).
- validation/: validation.json's shape and optimum, the parameter point its runs were made at (and
  point.json's, written with it), must be the point ./study validate takes now: analysis/optimum.json's (Latin hypercube profile) or
  doe.validate.sequential_point of calibrate.json (a profile calibrating sequentially).
"""
from pathlib import Path
from typing import Any

from core import layout, provenance
from core.jsonio import read_json
from core.names import FACTORS
from core.study import Study
from doe.validate import sequential_point

TOLERANCE = 1e-12        # factor values written and read back as JSON numbers


def _read(path: str | Path) -> Any:
    return read_json(path) if Path(path).is_file() else None


def _raise(message: str | None) -> None:
    if message:
        raise provenance.Stale(message)


def check_analysis(root: str | Path) -> None:
    """Stale unless analysis/ (when there) was made from the runs.csv of now."""
    folder = Path(root) / layout.ANALYSIS
    if folder.is_dir():
        _raise(provenance.stale(_read(folder / provenance.RECORD), root, "analysis/", "analyze"))


def check_calibration(root: str | Path) -> None:
    """Stale unless calibrate/calibrate.json (when there) goes with the rounds.csv (and runs.csv) of now."""
    cal = _read(layout.Paths(Path(root)).calibrate_json)
    if cal is not None:
        _raise(provenance.stale(cal.get("made_from"), root, "calibrate/", f"calibrate --shape {cal['shape']}"))


def current_point(study: Study) -> tuple[int, dict[str, float]] | None:
    """(shape, {factor: value}) ./study validate runs at now, None when its input is absent."""
    if study.calibrates_sequentially:
        cal = _read(study.paths.calibrate_json)
        return None if cal is None else (cal["shape"], sequential_point(study.config, cal)[0])
    opt = _read(study.paths.optimum_json)
    return None if opt is None else (opt["best_shape"], opt["optimum"])


def check_validation(study: Study) -> None:
    """Stale unless validation/validation.json (when there) was made at current_point."""
    paths = study.paths
    v = _read(paths.validation_json)
    if v is None:
        return
    point = _read(paths.point_json)
    if point is not None and (point["shape"] != v["shape"] or point["point"] != v["optimum"]):
        _raise(f"validation/{layout.POINT} and validation.json name other points (an interrupted ./study "
               "validate): run ./study validate")
    now = current_point(study)
    if now is None or now[0] != v["shape"] or any(abs(now[1][f] - v["optimum"][f]) > TOLERANCE for f in FACTORS):
        source = layout.CALIBRATE_JSON if study.calibrates_sequentially else f"{layout.ANALYSIS}/{layout.OPTIMUM_JSON}"
        _raise(f"validation/ was made at another parameter point than {source} gives: run ./study validate")


def check_report_inputs(study: Study) -> None:
    """Every check above, in the order of the pipeline (the first stale step is named)."""
    root = study.paths.root
    _raise(provenance.stale(_read(root / layout.COST_RECORD), root, layout.COST_CSV, "collect"))
    check_calibration(root)
    check_analysis(root)
    check_validation(study)
