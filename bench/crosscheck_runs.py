"""`./study crosscheck auger`: the same auger runs in YADE (runs.launch) and in LIGGGHTS
(bench.crosscheck) from the same resolved parameters, side by side.

Runs go under results/<profile>/crosscheck/{yade,liggghts}_<rpm>_seed<seed>/; a run finished
with the same physics hash is not repeated (either code). The two codes differ when their mean
mass flows are further apart than DIFFER_SD times the combined seed sd (two seeds or more;
with one seed the scatter is unknown and no verdict is given).
"""
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from bench import crosscheck
from core import names, result_schema
from core.jsonio import read_json, write_json
from core.params import child_input, mass_flow_only
from core.schema import ConfigError
from runs.launch import run_many

DIFFER_SD = 2.0
SHARED_ROLLING = names.DEFAULT_ROLLING   # the one rolling model both codes have (LIGGGHTS 3.8: rolling_friction cdt)
COMPARED = ("mass_flow_kg_s", "mass_flow_r2", "n_clumps_max", "volumetric_efficiency", "cpu_s")


def shares_rolling(cfg):
    """True when [numerics] rolling_model is the one LIGGGHTS can run too."""
    return cfg["numerics"]["rolling_model"] == SHARED_ROLLING


def check_rolling(cfg):
    """ConfigError unless shares_rolling(cfg)."""
    if not shares_rolling(cfg):
        raise ConfigError("numerics.rolling_model", cfg["numerics"]["rolling_model"],
                          f'"{SHARED_ROLLING}" for a code-to-code check (LIGGGHTS 3.8 has no centre-of-mass lever)')


def docs(cfg, profile, shape, rpms, seeds, sets):
    """{<rpm>_seed<seed>: child_input doc} of the auger (mass flow only) at each speed and seed;
    ConfigError when the rolling model is not one LIGGGHTS has (check_rolling)."""
    check_rolling(cfg)
    out = {}
    for rpm in rpms:
        for seed in seeds:
            name = f"{rpm:g}_seed{seed}"
            out[name] = child_input(cfg, "auger", {"profile": profile, "shape": int(shape), "seed": int(seed),
                                                   "rpm": float(rpm), **sets, **mass_flow_only(cfg)}, name)
    return out


def run_liggghts(doc, out, timeout, root):
    """LIGGGHTS result of `doc` in folder `out` (its result.json reused when the physics hash
    matches); None without liggghts."""
    done = Path(out) / names.RESULT
    if done.is_file() and read_json(done).get("physics_hash") == doc["physics_hash"]:
        return read_json(done)
    result = crosscheck.run_auger(doc, out, timeout, root)
    if result is not None:
        write_json(done, {**result, "physics_hash": doc["physics_hash"], "params": doc["params"]})
    return result


def run(cfg, root, docs, jobs, log=print):
    """YADE runs of `docs` (runs.launch.run_many), then the LIGGGHTS runs, `jobs` at a time:
    ({name: YADE result}, {name: LIGGGHTS result or None}, [failed YADE runs])."""
    root, timeout = Path(root), cfg["runner"]["run_timeout_s"]
    codes = run_many({f"yade_{n}": d for n, d in docs.items()}, root, timeout, root, jobs, "crosscheck", log)
    failed = sorted(n for n, c in codes.items() if c != 0)
    yade = {n: result_schema.load("auger", root / f"yade_{n}" / names.RESULT) for n in docs
            if codes[f"yade_{n}"] == 0}
    log(f"[crosscheck] LIGGGHTS: {len(docs)} runs on {jobs} worker{'s' * (jobs != 1)}")
    lig = liggghts_runs({f"liggghts_{n}": d for n, d in docs.items()}, root, timeout, root, jobs)
    if any(r is None for r in lig.values()):
        log("[crosscheck] LIGGGHTS not installed (Debian package liggghts): YADE side only")
    return yade, {n: lig[f"liggghts_{n}"] for n in docs}, failed


def liggghts_runs(docs, base, timeout, root, jobs):
    """{name: run_liggghts result} of `docs` in `base`/<name>, `jobs` at a time."""
    with ThreadPoolExecutor(jobs) as pool:
        return dict(zip(docs, pool.map(lambda n: run_liggghts(docs[n], Path(base) / n, timeout, root), docs)))


def _stats(results, key):
    values = [r[key] for r in results if r.get(key) is not None]
    return (float(np.mean(values)) if values else None,
            float(np.std(values, ddof=1)) if len(values) > 1 else None)


def compare(docs, yade, liggghts):
    """{rpm: {key: {yade, yade_sd, liggghts, liggghts_sd}, flow_difference_pct, verdict, seeds}}
    from the results of each code keyed like `docs` (module doc)."""
    out = {}
    for rpm in sorted({d["params"]["rpm"] for d in docs.values()}):
        names_at = [n for n, d in docs.items() if d["params"]["rpm"] == rpm]
        ours = [yade[n] for n in names_at if n in yade]
        other = [liggghts[n] for n in names_at if liggghts.get(n) is not None]
        row = {}
        for key in COMPARED:
            (y, y_sd), (g, g_sd) = _stats(ours, key), _stats(other, key)
            row[key] = {"yade": y, "yade_sd": y_sd, "liggghts": g, "liggghts_sd": g_sd}
        flow = row["mass_flow_kg_s"]
        both = flow["yade"] is not None and flow["liggghts"] is not None
        diff = 100.0 * (flow["liggghts"] - flow["yade"]) / flow["yade"] if both and flow["yade"] else None
        if not both:
            verdict = "one code only: no comparison"
        elif flow["yade_sd"] is None or flow["liggghts_sd"] is None:
            verdict = "one seed: run-to-run scatter unknown"
        else:
            scatter = float(np.hypot(flow["yade_sd"], flow["liggghts_sd"]))
            apart = abs(flow["liggghts"] - flow["yade"]) > DIFFER_SD * scatter
            verdict = (f"{'differ' if apart else 'agree'} (difference vs {DIFFER_SD:g} x combined seed sd "
                       f"{scatter:.3f} kg/s)")
        out[f"{rpm:g}"] = {**row, "flow_difference_pct": diff, "verdict": verdict, "seeds": len(ours)}
    return out


def lines(summary):
    """One printed line per speed of a compare() summary."""
    def kg(v):
        return "-" if v is None else f"{v:.3f} kg/s"
    return [f"{rpm} rpm: YADE {kg(r['mass_flow_kg_s']['yade'])}, LIGGGHTS {kg(r['mass_flow_kg_s']['liggghts'])}"
            + ("" if r["flow_difference_pct"] is None else f" ({r['flow_difference_pct']:+.1f} %)")
            + f"; {r['verdict']}" for rpm, r in summary.items()]
