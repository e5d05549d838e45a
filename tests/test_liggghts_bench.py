"""bench.liggghts: None without liggghts; a tiny settled multisphere bed timed with it."""
import shutil

import pytest

from bench import liggghts as liggghts_bench

KERNEL = [[0.0, 0.0, -2.285e-3, 4e-3], [0.0, 0.0, 3.745e-3, 2.54e-3]]
CORN = dict(young_pa=3.0e6, poisson=0.4, density_kg_m3=1280.0, restitution=0.2, friction=0.169,
            rolling_friction=0.0045, wall_young_pa=2.97e9, wall_poisson=0.35, wall_restitution=0.67,
            wall_friction=0.145, wall_rolling_friction=0.1, gravity_m_s2=9.81)
DT = 3.5e-5


def test_none_without_liggghts(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    assert liggghts_bench.sphere_steps_per_s(KERNEL, 60, (60, 30, 40), CORN, DT, 200, tmp_path / "run") is None
    assert not (tmp_path / "run").exists()


@pytest.mark.skipif(shutil.which("liggghts") is None, reason="liggghts not installed")
def test_tiny_bed(tmp_path):
    r = liggghts_bench.sphere_steps_per_s(KERNEL, 60, (60, 30, 40), CORN, DT, 200, tmp_path, timeout=60)
    assert {"sphere_steps_per_s", "atoms", "steps", "loop_time_s", "settle_steps", "input", "version",
            "model", "cpu_per_wall"} <= r.keys()
    assert r["model"] == "multisphere" and "3.8" in r["version"]
    assert r["atoms"] == 2 * 60 and r["steps"] == 200 and r["settle_steps"] > 0
    assert r["settled_ke_per_kg"] < liggghts_bench.KE_STOP
    assert r["sphere_steps_per_s"] > 0 and r["loop_time_s"] > 0
    assert r["input"] == str(tmp_path / "in.bench")
