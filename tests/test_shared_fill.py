"""Shared fills: a saved fill restarts as the same bed, a fill of another kernel is refused,
`./study fill-bias` pairs shared-fill and own-fill runs, `./study bench` writes its keys."""
import json
import shutil

import numpy as np
import pandas as pd

from conftest import run_rig, study


def test_saved_fill_restarts_as_the_same_bed(tmp_path):
    made = run_rig(tmp_path / "fill", "bucket", "save_fill=1", shape=2)
    saved = np.load(tmp_path / "fill" / "fill.npz")
    assert made["fill_file"] == str(tmp_path / "fill" / "fill.npz") and "aor_deg" not in made
    assert len(saved["radii"]) == 2 * made["n_clumps_filled"] and saved["centres"].shape == (len(saved["radii"]), 3)
    run = run_rig(tmp_path / "run", "bucket", f"fill_file={tmp_path / 'fill' / 'fill.npz'}", "cc_stat=0.5", shape=2)
    assert run["n_clumps_filled"] == made["n_clumps_filled"]
    # the same kernels; YADE integrates a clump's mass on a grid aligned with the axes, so a kernel
    # that turned while settling comes back with a mass a few 0.01 % different
    assert abs(run["fill_mass_kg"] / made["fill_mass_kg"] - 1) < 2e-3
    assert abs(run["fill_bulk_density_kg_m3"] / made["fill_bulk_density_kg_m3"] - 1) < 0.02
    assert run["fill_sim_time_s"] < 0.5 * made["fill_sim_time_s"]               # settled again, not poured
    assert abs(run["mass_in_box_kg"] + run["mass_discharged_kg"] - run["fill_mass_kg"]) < 1e-9


def test_fill_of_another_kernel_or_missing_file_is_refused(tmp_path):
    run_rig(tmp_path / "fill", "bucket", "save_fill=1", shape=2)
    fill = tmp_path / "fill" / "fill.npz"
    p = study("run-one", "bucket", "--profile", "smoke", "--shape", "1", "--set", f"fill_file={fill}",
              "--out", tmp_path / "other")
    assert p.returncode != 0 and not (tmp_path / "other" / "result.json").exists()
    assert "made with shape = 2 where this run has 1" in (tmp_path / "other" / "log.txt").read_text()
    p = study("run-one", "bucket", "--profile", "smoke", "--set", f"fill_file={tmp_path / 'none.npz'}",
              "--out", tmp_path / "missing")
    assert p.returncode == 2 and "fill_file" in p.stderr and not (tmp_path / "missing").exists()


def test_fill_bias_pairs_shared_and_own_fills(tmp_path):
    env = {"STUDY_RESULTS": str(tmp_path / "results")}
    p = study("fill-bias", "--profile", "smoke", "--seeds", "1", "2", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    root = tmp_path / "results" / "smoke" / "fill_bias"
    verdict = pd.read_csv(root / "fill_bias.csv")
    assert sorted(zip(verdict.test, verdict.corner)) == [("anchor", "high"), ("anchor", "low"),
                                                         ("bucket", "high"), ("bucket", "low")]
    assert (verdict.seeds == 2).all() and verdict.own_seed_sd_deg.notna().all()
    for test in ("bucket", "anchor"):
        for seed in (1, 2):
            fill = json.loads((root / "fills" / f"{test}_s2_seed{seed}_fill" / "result.json").read_text())
            shared = json.loads((root / "runs" / f"{test}_s2_low_seed{seed}_shared" / "params.json").read_text())
            assert shared["params"]["fill_file"].endswith(f"fills/{test}_s2_seed{seed}_fill/fill.npz")
            assert shared["params"]["cc_stat"] == 0.1 and fill["n_clumps_filled"] > 0
    p = study("fill-bias", "--profile", "smoke", "--seeds", "1", env=env)
    assert p.returncode == 2 and "--seeds" in p.stderr


def test_bench_writes_its_keys(tmp_path):
    env = {"STUDY_RESULTS": str(tmp_path / "results")}
    p = study("bench", "--profile", "smoke", "--steps", "50", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    b = json.loads((tmp_path / "results" / "bench" / "bench.json").read_text())
    for key in ("sphere_steps_per_s_core", "bare_yade_sphere_steps_per_s_core", "overhead_ratio", "core_h_per_run",
                "liggghts_sphere_steps_per_s_core", "yade_over_liggghts", "paper_design_core_h", "machine", "versions"):
        assert key in b, key
    assert b["sphere_steps_per_s_core"]["settled"] > 0 and b["overhead_ratio"] > 0
    assert set(b["fresh_process_speedup"]) == {"settled", "discharge"}
    th = b["threads_speedup"]                             # the same bed on 2 threads (2-core machines and up)
    assert th["threads"] == 2 and all(v > 0 for v in (*th["wall_speedup"].values(), *th["cpu_ratio"].values()))
    assert (b["liggghts_sphere_steps_per_s_core"] is None) == (shutil.which("liggghts") is None)
    assert b["paper_design_core_h"] == sum(h for t in b["core_h_per_run"].values() for h in t.values()) * 27
