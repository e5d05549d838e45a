"""`./study bench`: throughput of the project's bucket rig, of the same bed in a
bare YADE scene and in LIGGGHTS, and the cost of runs and of the paper design.

Figures are measured in one invocation, one thread each (and the bed again on 2 of YADE's threads, for
run-one --threads), so their ratios are meaningful on a shared machine; absolute rates move with its load.
"""
import json
import os
import platform

from bench import liggghts as liggghts_bench
from core import names
from core.jsonio import read_json, write_json
from core.params import child_input, resolve
from core.versions import versions
from doe import cost
from physics import clumps, elastic
from runs.launch import RunFailed, run_one, start, yade_command
from runs.watch import Limits

SHAPE = 2


def cpu_model():
    for line in open("/proc/cpuinfo"):
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def bare_yade(bed_file, steps, timeout, out):
    """sphere-steps/s of the saved bed in a bare YADE scene (yade_scripts/bench_bare.py), run in `out`."""
    log = out / "bare.log"
    log.unlink(missing_ok=True)
    rc = start(yade_command("bench_bare", bed_file, steps), out, log, out, limits=Limits(timeout))   # no heartbeat
    text = log.read_text()
    line = [ln for ln in text.splitlines() if ln.startswith("JSON")]
    if rc or not line:
        raise RunFailed(f"bare YADE bench failed (exit {rc}):\n{text[-2000:]}")
    return json.loads(line[-1][4:])


def liggghts(study, ours):
    """The same bed (kernel count, box, dt, Hertz + constant-torque rolling) of the study's profile in
    LIGGGHTS, run in bench/liggghts, or None."""
    cfg = study.config
    p = resolve(cfg, "bucket", {"profile": study.profile, "shape": SHAPE})
    corn, wall = cfg["materials"]["corn"], cfg["materials"]["acrylic"]
    young = lambda m: elastic.young(m["shear_modulus_pa"], m["poisson"])  # noqa: E731
    material = dict(young_pa=young(corn), poisson=corn["poisson"], density_kg_m3=p["density_kg_m3"],
                    restitution=p["cc_rest"], friction=p["cc_stat"], rolling_friction=p["cc_roll"],
                    wall_young_pa=young(wall), wall_poisson=wall["poisson"], wall_restitution=p["ca_rest"],
                    wall_friction=p["ca_stat"], wall_rolling_friction=p["ca_roll"],
                    gravity_m_s2=cfg["numerics"]["gravity_m_s2"])
    return liggghts_bench.sphere_steps_per_s(
        clumps.template(cfg, SHAPE).tolist(), ours["n_kernels"], (p["length_mm"], p["width_mm"], p["fill_height_mm"]),
        material, ours["dt_s"], ours["settled"]["steps"], study.paths.bench / "liggghts")


def measured_core_hours(cfg, rate, costs):
    """{test: {shape: core-h per run}} of the paper design, its share of a shared fill included:
    measured paper runs (`costs`: results/paper/cost.csv) where they exist, else the doe.cost estimate
    at `rate` (sphere-steps/s/core); and the source of each."""
    import pandas as pd

    measured = pd.read_csv(costs) if costs.is_file() else pd.DataFrame(columns=["test", "shape", "cpu_h_mean"])
    points = cfg["profiles"]["paper"]["doe_points"]
    out, source = {}, {}
    for test in ("bucket", "anchor"):
        for shape in cfg["profiles"]["paper"]["shapes"]:
            row = measured[(measured.test == test) & (measured["shape"] == shape)]
            key = f"{shape}"
            if len(row):
                fill = float(row.fill_cpu_h.iloc[0]) if "fill_cpu_h" in row else 0.0
                out.setdefault(test, {})[key] = float(row.cpu_h_mean.iloc[0]) + fill / points
                source[f"{test}_{shape}"] = "measured"
            else:
                out.setdefault(test, {})[key] = cost.run_core_hours(cfg, "paper", test, shape, rate)
                source[f"{test}_{shape}"] = "estimated"
    return out, source


def bench_run(cfg, out, profile, timeout, threads=1, **extra):
    """yade_scripts/bench.py on the 2-sphere bucket into `out` on `threads` OpenMP threads; returns its result.json."""
    doc = child_input(cfg, "bucket", {"profile": profile, "shape": SHAPE, **extra}, out.name, "bench")
    rc = run_one(doc, out, Limits(timeout, cfg["runner"]["stall_timeout_s"]), threads=threads)
    if rc != 0:
        raise RunFailed(f"bench run failed (exit {rc}); log: {out / names.LOG}")
    return read_json(out / names.RESULT)


def threads_speedup(one, many):
    """{threads (YADE's own count in the run `many`), wall_speedup, cpu_ratio} per phase (settled, discharge) of
    the same bed timed on 1 and N OpenMP threads (bench results `one`, `many`): wall on 1 / on N, CPU on N / on 1."""
    return {"threads": many["threads"],
            "wall_speedup": {k: one[k]["wall_s"] / many[k]["wall_s"] for k in ("settled", "discharge")},
            "cpu_ratio": {k: many[k]["cpu_s"] / one[k]["cpu_s"] for k in ("settled", "discharge")}}


def run_bench(study, steps, timeout):
    """Run all parts on the bucket of the study's profile (core.study.Study; paper: the full rig) in
    results/bench; write and return bench.json there (the cost of runs: measured_core_hours, from the paper
    profile's cost.csv).

    The bed is timed twice: in the process that poured it ("poured", how a run with doe.fill =
    "per_run" runs) and in a fresh process that loaded it ("from_fill", a run from a shared fill).
    The throughput reported is the one of the config's doe.fill; the overhead compares the
    bare scene with "from_fill": the same saved bed, each in a fresh process, so that only the
    study code differs."""
    cfg, profile, out = study.config, study.profile, study.paths.bench
    costs = study.sibling("paper").paths.cost_csv
    out.mkdir(parents=True, exist_ok=True)
    os.environ["STUDY_BENCH_STEPS"] = str(steps)
    poured = bench_run(cfg, out / "poured", profile, timeout)
    from_fill = bench_run(cfg, out / "from_fill", profile, timeout, fill_file=str(out / "poured" / names.FILL_NPZ))
    threads = min(2, os.cpu_count() or 1)          # a long run's wall time on YADE's threads (run-one --threads)
    threaded = threads > 1 and bench_run(cfg, out / f"from_fill_{threads}threads", profile, timeout, threads,
                                         fill_file=str(out / "poured" / names.FILL_NPZ))
    ours = from_fill if cfg["doe"]["fill"] == "shared" else poured
    bare = bare_yade(out / "from_fill" / "bed.yade.gz", ours["settled"]["steps"], timeout, out)
    lig = liggghts(study, ours)
    settled = ours["settled"]["sphere_steps_per_s"]
    st = ours["settled"]
    settled_wall = 0.5 * (st["spheres_start"] + st["spheres_end"]) * st["steps"] / st["wall_s"]
    per_run, source = measured_core_hours(cfg, settled, costs)
    design = cfg["profiles"]["paper"]["doe_points"] * sum(h for t in per_run.values() for h in t.values())
    fill_cpu = {k: r["cpu_s"] - r["settled"]["cpu_s"] - r["discharge"]["cpu_s"]
                for k, r in (("poured", poured), ("from_fill", from_fill))}
    result = {
        "sphere_steps_per_s_core": {"settled": settled, "discharge": ours["discharge"]["sphere_steps_per_s"]},
        "bare_yade_sphere_steps_per_s_core": bare["sphere_steps_per_s"],
        "overhead_ratio": bare["sphere_steps_per_s"] / from_fill["settled"]["sphere_steps_per_s"],
        "fill": cfg["doe"]["fill"],
        # the same code on the same bed, reloaded in a fresh process vs still in the process that poured it
        "fresh_process_speedup": {k: from_fill[k]["sphere_steps_per_s"] / poured[k]["sphere_steps_per_s"]
                                  for k in ("settled", "discharge")},
        "fill_cpu_s_by_start": fill_cpu,
        # the same bed from the same fill on YADE's OpenMP threads: what run-one --threads buys a long run
        "threads_speedup": threaded and threads_speedup(from_fill, threaded),
        "per_step_rolling_hook_cpu_ratio": bare["per_step_hook_cpu_ratio"],
        "liggghts_sphere_steps_per_s_core": lig and lig["sphere_steps_per_s"],
        # LIGGGHTS reports wall time only: the ratio compares wall-time rates of both engines
        "yade_over_liggghts": lig and settled_wall / lig["sphere_steps_per_s"],
        "liggghts": lig or "not installed (Debian package liggghts): comparison skipped",
        "core_h_per_run": per_run, "core_h_source": source, "paper_design_core_h": design,
        "paper_design_h_on_2_cores": design / 2, "paper_design_h_on_64_cores": design / 64,
        "bed": {"kernels": ours["n_kernels"], "shape": SHAPE, "profile": profile, "dt_s": ours["dt_s"],
                "steps": ours["settled"]["steps"], "spheres": ours["settled"]["spheres_start"]},
        "poured": poured, "from_fill": from_fill, "bare": bare,
        "machine": {"cpu": cpu_model(), "cores": os.cpu_count(), "platform": platform.platform()},
        "versions": {**versions(), "yade": poured["versions"]["yade"]}}
    write_json(study.paths.bench_json, result)
    return result
