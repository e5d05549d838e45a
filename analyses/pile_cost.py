"""What a Table 4 pile costs, and what a frozen core could take from it (issue 37), from the pile runs kept in
reference/table4/ (finished, or unfinished with their checkpoint):

1. the cost law: a step of the pour costs in proportion to the kernels in the scene, and those grow with the mass m
   on the plate poured at a steady rate, so the CPU time to m grows as m ** 2; per run a = CPU / m ** 2 [CPU s per
   kg ** 2] (result cpu_s_total and on_plate_kg, or the checkpoint's book), and the 10-40 kg pours projected by the
   mean a of the full-size runs on Table 4's plate per stream (a slower stream takes more steps per kg; CPU summed
   over YADE's threads, on the runs' machines). The kernels in flight add a term linear in m, so a read at a small mass
   overestimates the projection;
2. where the steps went over each whole pour (each YADE engine's wall time and the rig's Python parts, resumes
   included: result time_split_total_s or the checkpoint's book) for the runs that record it;
3. the frozen core's reach on each kept checkpoint: the share of the landed kernels deeper than
   freeze_depth_kernels kernel lengths under their column's top (columns one kernel length wide, as
   yade_scripts/pile_state.Core) and of those also slower than freeze_speed_m_s, the kernels' speed and
   outward radial speed per depth layer (a pile spreading over the plate as a whole has no core at rest).

    python3 -m analyses.pile_cost [--runs GLOB] [--config PATH] [--out FILE]
"""
import glob
import json
from pathlib import Path

import numpy as np

from analyses.common import main_of
from core import layout, names
from core.jsonio import read_json
from physics import clumps

OUT = Path("table4") / "pile_cost.txt"
MASSES_KG = (10, 20, 30, 40)          # Table 4's pile masses


def kernel_length(cfg, shape):
    """Length [m] of a kernel of `shape` along its template's axis (yade_scripts/pile.py Pile.kernel_len)."""
    t = np.asarray(clumps.template(cfg, shape))
    return float(np.ptp(t[:, 2] + [[-1], [1]] * t[:, 3]))


def state(run):
    """(on_plate_kg, cpu_s, kernels, finished) of a pile run folder: its result.json, else its checkpoint's book."""
    if (run / names.RESULT).is_file():
        r = read_json(run / names.RESULT)
        return r["on_plate_kg"], r.get("cpu_s_total", r["cpu_s"]), r["n_clumps"], True
    with np.load(run / names.CHECKPOINT_NPZ) as d:
        book = json.loads(str(d["book"]))
        return book["on_plate_kg"], book["cpu_before_s"], len(d["pos"]), False


def core_reach(cfg, run, p):
    """Report lines on the frozen core's reach in the checkpoint of `run`, of parameters `p` (module doc, 3)."""
    length = kernel_length(cfg, p["shape"])
    with np.load(run / names.CHECKPOINT_NPZ) as d:
        c, v = d["pos"][d["landed"]], d["vel"][d["landed"]].astype(float)
    cols, where = np.unique(np.floor(c[:, :2] / length).astype(np.int64), axis=0, return_inverse=True)
    top = np.full(len(cols), -np.inf)
    np.maximum.at(top, where.ravel(), c[:, 2])
    depth = (top[where.ravel()] - c[:, 2]) / length                       # [kernel lengths]
    speed = np.linalg.norm(v, axis=1)
    centre = np.median(c[:, :2], axis=0)
    out = c[:, :2] - centre
    radial = (v[:, :2] * out).sum(axis=1) / np.maximum(np.linalg.norm(out, axis=1), 1e-9)
    deep = depth > p["freeze_depth_kernels"]
    lines = [f"  {run.name}: {len(c)} landed kernels, {(c[:, 2].max() - c[:, 2].min()) * 1e3:.0f} mm high; "
             f"deeper than {p['freeze_depth_kernels']:g} kernel lengths: {deep.mean():.1%}, and slower than "
             f"{p['freeze_speed_m_s'] * 1e3:g} mm/s too: {(deep & (speed < p['freeze_speed_m_s'])).mean():.1%}"]
    for lo, hi in ((0, 1), (1, 2), (2, 4), (4, np.inf)):
        m = (depth >= lo) & (depth < hi)
        if m.any():
            lines.append(f"    depth {lo}-{hi:g} kernel lengths: {m.sum():6d} kernels, speed median "
                         f"{np.median(speed[m]) * 1e3:5.1f} mm/s (10-90 %: {np.percentile(speed[m], 10) * 1e3:.1f}-"
                         f"{np.percentile(speed[m], 90) * 1e3:.1f}), outward {radial[m].mean() * 1e3:+5.1f} mm/s")
    return lines


def split_lines(run):
    """Report line of where a pile run's wall time went over its whole pour (result time_split_total_s, else its
    checkpoint's book split_before_s), as shares; [] for runs made before either was recorded."""
    if (run / names.RESULT).is_file():
        split = read_json(run / names.RESULT).get("time_split_total_s")
    else:
        with np.load(run / names.CHECKPOINT_NPZ) as d:
            split = json.loads(str(d["book"])).get("split_before_s")
    if not split:
        return []
    total = sum(split.values())
    return [f"  {run.name} ({total:,.0f} s of wall accounted for): "
            + ", ".join(f"{k} {s / total:.1%}" for k, s in sorted(split.items(), key=lambda kv: -kv[1]) if s > 0)]


def report(cfg, args):
    """The three parts of the module doc over the pile runs matching args.runs."""
    kept = layout.reference_dir(cfg) / "table4"
    patterns = [args.runs] if args.runs else [str(kept / "pile_*"), str(kept / "ab_*" / "replay_*")]
    found = [Path(d) for pattern in patterns for d in sorted(glob.glob(pattern))
             if (Path(d) / names.RESULT).is_file() or (Path(d) / names.CHECKPOINT_NPZ).is_file()]
    if not found:
        raise SystemExit(f"no pile run (result.json or checkpoint.npz) matches {' or '.join(patterns)}")
    lines = ["1. cost law, CPU = a m ** 2 (CPU summed over YADE's threads; m: mass on the plate)"]
    params = {run: read_json(run / names.PARAMS)["params"] for run in found}
    table4: dict[str, list[float]] = {}             # the runs on Table 4's plate at full size, by their stream
    for run in found:
        m, cpu, n, done = state(run)
        p = params[run]
        a = cpu / m ** 2
        drop = p.get("plate_drop_mm")                     # not recorded by the first rule's runs
        if drop == cfg["rigs"]["pile"]["plate_drop_mm"] and p["profile"] == "paper":
            table4.setdefault(Path(p["stream_file"]).parent.name or "the stream", []).append(a)
        plate = f"plate {drop:g} mm under the outlet" if drop else "plate drop not recorded"
        lines.append(f"  {run.name}: {m:.2f} kg, {cpu:,.0f} CPU s, {n} kernels, {plate}, "
                     f"{'finished' if done else 'checkpoint'}: a = {a:.0f}")
    for name, values in table4.items():       # a slower stream takes more steps per kg: a per stream
        a = float(np.mean(values))
        lines.append(f"  full size on Table 4's plate from {name}, a = {a:.0f} (mean of {len(values)}): "
                     + ", ".join(f"{m} kg {a * m ** 2 / 3600:.1f} core-h" for m in MASSES_KG))
    lines += ["2. where the steps went (share of the wall time each part accounts for)"]
    lines += [x for run in found for x in split_lines(run)] or ["  no kept run records it yet"]
    lines += ["3. the frozen core's reach on the kept checkpoints"]
    lines += [x for run in found if (run / names.CHECKPOINT_NPZ).is_file() for x in core_reach(cfg, run, params[run])]
    return "\n".join(lines)


main = main_of("analyses.pile_cost", __doc__, OUT, report, options=(("--runs", "glob of pile run folders"),))


if __name__ == "__main__":
    main()
