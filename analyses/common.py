"""What the analyses share: their command line, where their runs are, and how they write their result."""
import argparse
import glob
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from core import config, layout, names, reference
from core.schema import ConfigError
from core.jsonio import read_json
from core.names import FACTORS
from core.versions import versions
from core.problem import K, CalibrationProblem, bounds, targets
from postproc import surrogates
from doe import sequential

CALIBRATE_VS_LHS = Path("calibrate_vs_lhs") / "quick_s2"   # issue 17's comparison (reference/README.md)


def arguments(doc, out, argv=None, extra=(), options=()):
    """(cfg, args) of an analysis' command line: --config (default config/study.toml), --out (default
    `out`, a path relative to the reference folder), the `extra` (flag, help) switches and the `options`
    (flag, help) taking a value."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("--config", help="the study's config (default config/study.toml)")
    p.add_argument("--out", help=f"where the result is written (default <reference folder>/{out})")
    for flag, text in extra:
        p.add_argument(flag, action="store_true", help=text)
    for flag, text in options:
        p.add_argument(flag, help=text)
    args = p.parse_args(argv)
    try:
        cfg = config.load(args.config)
    except ConfigError as e:
        sys.exit(f"error: {e}")
    args.out = Path(args.out) if args.out else layout.reference_dir(cfg) / out
    return cfg, args


def comparison(cfg):
    """The folder of issue 17's comparison in the study's reference folder."""
    return layout.reference_dir(cfg) / CALIBRATE_VS_LHS


def runs(cfg, pattern):
    """The run folders (sorted) matching the glob `pattern` that have a result and the study's material."""
    return reference.usable(cfg, [Path(d) for d in sorted(glob.glob(str(pattern))) if (Path(d) / names.RESULT).is_file()])


def angle(folder):
    """aor_deg [deg] of a run folder's result.json."""
    return read_json(Path(folder) / names.RESULT)["aor_deg"]


def factors(folder):
    """{factor: value} of a run folder's params.json."""
    params = read_json(Path(folder) / names.PARAMS)["params"]
    return {f: params[f] for f in FACTORS}


def pairs(cfg, folder, pattern="*"):
    """DataFrame (run, factors, bucket_aor_deg, anchor_aor_deg) of the runs <folder>/bucket_s2_<pattern> and
    their anchor twins (anchor_s2_<same>), both with a result and of the study's material."""
    rows = []
    for bucket in runs(cfg, Path(folder) / f"bucket_s2_{pattern}"):
        anchor = bucket.with_name(bucket.name.replace("bucket_", "anchor_", 1))
        if runs(cfg, anchor):
            rows.append({"run": bucket.name.split("_s2_")[1], **factors(bucket),
                         "bucket_aor_deg": angle(bucket), "anchor_aor_deg": angle(anchor)})
    return pd.DataFrame(rows)


def paired(cfg, folder, pattern):
    """pairs of the comparison's `folder`/runs (e.g. "lhs27", "p*")."""
    return pairs(cfg, comparison(cfg) / folder / "runs", pattern)


def write(path, module, text):
    """Print `text` and write it to `path` below a first line naming the analysis and the project commit (as it
    was when the process first asked: core.versions)."""
    print(text)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(f"# python3 -m {module} at project commit {versions()['project']}\n{text}\n")


def seed_sd(cfg):
    """{response: seed sd [deg]} the comparison's calibration fixed (calibrate/seed_sd.json)."""
    return read_json(comparison(cfg) / "calibrate" / "seed_sd.json")["sd"]


def problem(cfg, sds, seed=None):
    """The study's CalibrationProblem with seed sd `sds` {response: deg}, seeded `seed` (default doe.seed)."""
    return CalibrationProblem(bounds(cfg), targets(cfg), dict(sds), cfg["doe"]["seed"] if seed is None else seed)


def half_bands(targets, sds):
    """{response: half width [deg] of the calibrated set's band}: K sqrt(lab sd^2 + seed sd^2) (core.problem)."""
    return {r: K * np.hypot(targets[r][1], sds[r]) for r in targets}


def gp_models(cfg, design, seed, sds, discrepancy=False):
    """{response: GP} of both angles of a paired() design (doe.sequential.fit_models, GP seed `seed`); with
    `discrepancy`, each with its 5-fold CV model discrepancy added (postproc.surrogates.discrepancy_sd, as
    ./study analyze's chosen surrogates; ./study calibrate's have none)."""
    p, responses = problem(cfg, sds, seed), ("bucket_aor_deg", "anchor_aor_deg")
    X, Y = design[list(FACTORS)], {r: design[r].to_numpy() for r in responses}
    models = sequential.fit_models(X, Y, p)
    for r, m in models.items():
        if discrepancy:
            m.discrepancy_sd = surrogates.discrepancy_sd(*surrogates.cv_predictions("gp", X, Y[r], 5, seed, p.bounds,
                                                                                    sds[r]), sds[r])
    return models


def main_of(name, doc, out, text, extra=(), options=()):
    """The main(argv=None) of analysis `name` (analyses.<module>), each analysis' in one line
    (`main = main_of(...)`): its command line (arguments(doc, out, argv, extra, options)), then
    write(args.out, name, text(cfg, args)), text(cfg, args) giving the analysis' text."""
    def main(argv=None):
        cfg, args = arguments(doc, out, argv, extra, options)
        write(args.out, name, text(cfg, args))
    return main
