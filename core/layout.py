"""Where a study's files live: results/<profile>/ and its sub-folders, every file name once (the names
of a run folder's own files are core.names'); Paths names them for one results folder."""
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from core.config import ROOT
from core.schema import ConfigError

DEFAULT_RESULTS = ROOT / "results"   # the results root without --results or $STUDY_RESULTS
RUNS = "runs"                # one folder per design run: runs/<run_id>/
BATCH = "batch"              # yade-batch tables (batch/fills: shared fills)
FILLS = "fills"
ANALYSIS = "analysis"
VALIDATION = "validation"
POINT = "point.json"         # validation/point.json: the point ./study validate ran at (shape, point, rule, set)
VALIDATION_JSON = "validation.json"
EXPORT = "export"            # ./study export: the calibrated material for other DEM codes
REPORT = "report"
INDEX_HTML = "index.html"
SUMMARY_JSON = "summary.json"
CALIBRATE = "calibrate"      # ./study calibrate: its batch/, runs/, rounds.csv, calibrate.json
CALIBRATE_MF = "calibrate_mf"        # ./study calibrate --low-fidelity: the same files
CALIBRATE_JSON = "calibrate.json"
ROUNDS_CSV = "rounds.csv"
ROUNDS_JSON = "rounds.json"          # a two-fidelity campaign's rounds (its folder, doe.calibrate_mf)
VALIDATION_SET_JSON = "validation_set.json"   # the full-size auger across a two-fidelity set (doe.validate_set)
SEED_SD_JSON = "seed_sd.json"        # a calibration's seed-to-seed sd, fixed at its first start
LOGS = "logs"
RUNNER = ".runner"           # a results folder's runner state: its lock and the processes it started
LOCK_JSON, CHILDREN_JSON = "lock.json", "children.json"
WALL_LOG = "wall.log"        # ./run_all.sh: '<invocation> <epoch s> <event>' at its start and after each step
RUNS_CSV = "runs.csv"
DESIGN_CSV = "design.csv"
COST_CSV = "cost.csv"
COST_RECORD = "cost.made_from.json"  # {"runs.csv": sha256} of the runs.csv cost.csv was made from (core.provenance)
COST_ESTIMATE = "cost_estimate.json"   # ./study design's estimate, the paper-scale calibration both ways
DENSITY = "density"          # ./study density: density/density.json
DENSITY_JSON = "density.json"
BENCH = "bench"              # ./study bench: results/bench/bench.json (beside the profiles' folders)
BENCH_JSON = "bench.json"
MSE_CSV, SHAPES_CSV, PROFILES_CSV, NOISE_CSV = "mse.csv", "shapes.csv", "profiles.csv", "noise.csv"   # analysis/
METAMODELS_JSON, OPTIMUM_JSON, CALIBRATION_JSON = "metamodels.json", "optimum.json", "calibration.json"
SAMPLES_CSV = "desirability_samples.csv"
RIG_CHECK, FILL_BIAS = "rig_check", "fill_bias"            # side studies: <name>/<name>.json|csv, runs.csv
AUGER_ASSUMPTIONS, ASSUMPTIONS_CSV = "auger_assumptions", "assumptions.csv"
CROSSCHECK, CROSSCHECK_JSON = "crosscheck", "crosscheck.json"
TABLE4 = "table4"            # ./study table4: its run folders (results/<profile>/table4/), its kept runs (reference/table4/)
REFERENCE_RUN = "reference_run"   # ./study reference-run: the budget's reference run, timed in each ./run_all.sh (postproc.budget)


def reference_dir(cfg: Mapping[str, Any]) -> Path:
    """The study's folder of runs kept in the repository ([study] reference_dir, relative to the project
    folder; reference/README.md): its runs count only with the study's material (core.reference)."""
    return ROOT / cfg["study"]["reference_dir"]


def kept_dir(cfg: Mapping[str, Any], profile: str, shape: int) -> Path | None:
    """The folder a profile's sequential chain (calibrate, validate) keeps its runs of kernel `shape` in as
    they finish (doe.keeper): reference/<sequential.keep_runs>/<profile>_s<shape>; None for a profile
    that keeps none."""
    keep = (cfg["profiles"][profile].get("sequential") or {}).get("keep_runs")
    return reference_dir(cfg) / keep / f"{profile}_s{shape}" if keep else None


def kept_wall_log(cfg: Mapping[str, Any], profile: str) -> Path | None:
    """The wall.log of the folder the profile's sequential chain keeps its runs in (kept_dir), or None."""
    seq = cfg["profiles"][profile].get("sequential")
    kept = kept_dir(cfg, profile, seq["shape"]) if seq else None
    return kept / WALL_LOG if kept else None


def _at(*parts: str) -> property:
    """The property naming root/<parts> of a Paths."""
    return property(lambda self: self.root.joinpath(*parts))


def _each(*names: str) -> tuple[property, ...]:
    """The properties naming root/<name> of a Paths, one per name."""
    return tuple(_at(n) for n in names)


def _folder(folder: str, *files: str) -> tuple[property, ...]:
    """The properties naming root/<folder> and each root/<folder>/<file> of a Paths."""
    return (_at(folder), *(_at(folder, f) for f in files))


@dataclass(frozen=True)
class Paths:
    """The files of one results folder, root = <results root>/<profile>."""
    root: Path

    def sibling(self, profile: str) -> "Paths":
        """The results folder of another profile (or of ./study bench) under the same results root."""
        return Paths(self.root.parent / profile)

    def analysis_csv(self, name: str) -> Path:
        """analysis/<name>.csv (the calibration's tables: calibrated_set, surrogates, sobol, pareto)."""
        return self.root / ANALYSIS / f"{name}.csv"

    runs, batch, runs_csv, design_csv, cost_csv, cost_estimate, calibrate_mf, export = _each(
        RUNS, BATCH, RUNS_CSV, DESIGN_CSV, COST_CSV, COST_ESTIMATE, CALIBRATE_MF, EXPORT)
    density, density_json = _folder(DENSITY, DENSITY_JSON)
    bench = property(lambda self: self.root.parent / BENCH)     # results/bench: ./study bench's folder
    bench_json = property(lambda self: self.bench / BENCH_JSON)
    analysis, mse_csv, shapes_csv, profiles_csv, metamodels_json, optimum_json, calibration_json = _folder(
        ANALYSIS, MSE_CSV, SHAPES_CSV, PROFILES_CSV, METAMODELS_JSON, OPTIMUM_JSON, CALIBRATION_JSON)
    validation, validation_json, point_json = _folder(VALIDATION, VALIDATION_JSON, POINT)
    calibrate, calibrate_json, rounds_csv = _folder(CALIBRATE, CALIBRATE_JSON, ROUNDS_CSV)
    rig_check, rig_check_json, rig_check_csv = _folder(RIG_CHECK, f"{RIG_CHECK}.json", f"{RIG_CHECK}.csv")
    fill_bias, fill_bias_csv = _folder(FILL_BIAS, f"{FILL_BIAS}.csv")
    auger_assumptions, assumptions_csv = _folder(AUGER_ASSUMPTIONS, ASSUMPTIONS_CSV)
    crosscheck, crosscheck_json = _folder(CROSSCHECK, CROSSCHECK_JSON)
    report, index_html, summary_json = _folder(REPORT, INDEX_HTML, SUMMARY_JSON)
    wall_log = _at(LOGS, WALL_LOG)


def run_dir(top: str | Path, row: Mapping[str, Any]) -> Path:
    """The run folder of a runs.csv row {run_id[, run_dir]}: its run_dir (relative to the results folder
    `top`: runs/<id> for the design's runs, calibrate/runs/<id> for ./study calibrate's), else runs/<run_id>."""
    rel = row.get("run_dir")
    return Path(top) / (rel if isinstance(rel, str) and rel else f"{RUNS}/{row['run_id']}")


def check_paths(results: Path, out: str | Path | None = None) -> None:
    """ConfigError naming the first path the YADE children cannot use: the project folder, the
    results root `results` and `out` (run-one's --out) must be printable ASCII, since YADE's table
    reader decodes ASCII only (UnicodeDecodeError on a run folder named in a table). Spaces are allowed."""
    for key, path in (("project folder", ROOT), ("--results (or $STUDY_RESULTS)", results), ("--out", out)):
        if path is not None and not (str(path).isascii() and str(path).isprintable()):
            raise ConfigError(key, str(path), "a path of printable ASCII characters (YADE's table reader "
                              "reads nothing else; spaces are fine)")
