"""The two calibration rigs at smoke scale: every shape runs, mass is
conserved, the result keys are there, and the angles follow friction."""
import csv
import json

import pytest

from conftest import run_rig, study

BUCKET_KEYS = {"aor_deg", "mse_mm2", "profile_x_mm", "profile_h_mm", "fill_mass_kg", "fill_bulk_density_kg_m3",
               "mass_discharged_kg", "n_clumps", "sim_time_s", "steps", "cpu_s", "scale"}
ANCHOR_KEYS = {"aor_deg", "aor_positions_deg", "mse_deg2", "heap_mass_kg", "n_clumps", "sim_time_s", "steps",
               "cpu_s", "scale"}


@pytest.mark.parametrize("shape", [1, 2, 5, 13])
def test_bucket_runs_and_conserves_mass(tmp_path, shape):
    r = run_rig(tmp_path / "b", "bucket", shape=shape)
    assert BUCKET_KEYS <= set(r)
    assert r["fill_mass_kg"] == pytest.approx(r["mass_in_box_kg"] + r["mass_discharged_kg"], rel=1e-9)
    assert r["mass_discharged_kg"] > 0 and r["n_clumps"] > 0
    assert len(r["profile_x_mm"]) == len(r["profile_h_mm"]) == 12          # 60 mm box, 5 mm cells
    assert r["scale"]["length_mm"] == [250.0, 60.0]                           # says it is not the paper's rig
    assert 300 < r["fill_bulk_density_kg_m3"] < 1280
    with open(tmp_path / "b" / "profile.csv") as f:
        assert next(csv.reader(f)) == ["x_mm", "h_sim_mm", "h_lab_mm"]
    assert (tmp_path / "b" / "particles.vtk").is_file() and (tmp_path / "b" / "geometry_box.vtk").is_file()


@pytest.mark.parametrize("shape", [1, 2, 5, 13])
def test_anchor_runs_and_holds_a_heap(tmp_path, shape):
    r = run_rig(tmp_path / "a", "anchor", shape=shape)
    assert ANCHOR_KEYS <= set(r)
    assert len(r["aor_positions_deg"]) == 4
    assert 0 < r["heap_mass_kg"] < r["fill_mass_kg"]
    assert r["aor_deg"] == pytest.approx(sum(r["aor_positions_deg"]) / 4)
    assert r["mse_deg2"] == pytest.approx(sum((a - 29.8) ** 2 for a in r["aor_positions_deg"]) / 4)


LOW = ("cc_stat=0.1", "cc_roll=0.0")
HIGH = ("cc_stat=0.55", "cc_roll=0.1")
# Smoke rigs are too small for a pile to form; this check uses mid-size rigs
# (the anchor plate must be several kernels wide) and a faster anchor lift.
MID = {"bucket": ("length_mm=100", "width_mm=40", "height_mm=70", "fill_height_mm=70"),
       "anchor": ("cylinder_diameter_mm=120", "cylinder_height_mm=40", "fill_height_mm=40", "anchor_side_mm=80",
                  "lift_speed_m_s=0.1")}


@pytest.mark.parametrize("rig", ["bucket", "anchor"])
def test_angle_rises_from_low_to_high_friction_corner(tmp_path, rig):
    low = run_rig(tmp_path / "low", rig, *MID[rig], *LOW, shape=1)
    high = run_rig(tmp_path / "high", rig, *MID[rig], *HIGH, shape=1)
    assert high["aor_deg"] > low["aor_deg"] + 8.0, (low["aor_deg"], high["aor_deg"])
    if rig == "bucket":
        assert high["mass_discharged_kg"] < low["mass_discharged_kg"]
    else:
        assert high["heap_mass_kg"] > low["heap_mass_kg"]


def test_density_adjustment_reaches_the_target_bulk_density(tmp_path):
    p = study("density", "--profile", "smoke", "--shape", "1", "--target", "600",
              env={"STUDY_RESULTS": str(tmp_path)})
    assert p.returncode == 0, p.stdout + p.stderr
    d = json.loads((tmp_path / "smoke" / "density" / "density.json").read_text())["1"]
    assert d["adjusted_particle_density_kg_m3"] == pytest.approx(
        1280.0 * 600 / d["table3_fill_bulk_density_kg_m3"])
    assert d["adjusted_fill_bulk_density_kg_m3"] == pytest.approx(600, rel=0.03)


def test_adjusted_density_profile_needs_the_adjustment_first(tmp_path, config_copy):
    path = config_copy(('doe_points = 3\nparticle_density = "table3"', 'doe_points = 3\nparticle_density = "adjusted"'))
    p = study("--config", path, "--results", tmp_path, "design", "--profile", "smoke")
    assert p.returncode == 2 and "particle_density" in p.stderr and "./study density" in p.stderr
    assert not (tmp_path / "smoke").exists()


def test_a_material_limited_heap_is_flagged_not_measured(tmp_path):
    """The smoke anchor (25 mm of fill on a 46 mm plate) cannot hold a heap at high friction: its flat top
    reaches the plate edge, and the result says so; the mid-size rig at low friction holds a real heap."""
    limited = run_rig(tmp_path / "limited", "anchor", *HIGH, shape=1)
    assert limited["saturated"] and limited["saturation_reason"]
    heap = run_rig(tmp_path / "heap", "anchor", *MID["anchor"], *LOW, shape=1)
    assert not heap["saturated"] and heap["saturation_reason"] is None
    assert heap["apex_height_mm"] < heap["available_mm"]


def test_a_free_lift_stops_once_the_heap_stands_free_and_holds_the_same_heap(tmp_path):
    """lift_until = "free" ends the lift once no kernel on the plate has touched one off it for 0.1 s, before
    the plate reaches lift_clearance_mm above the fill; the same seed lifted to that height holds the same
    heap (kernels and mass within 5 %; measured 1 % on the machines of 2026-12-18, 3.3 % (289 of 299 kernels) on
    an AMD EPYC, 2026-12-21: one chaotic realisation per machine): past that point the lift only moves the heap along.
    The mid-size anchor with a 40 mm clearance: its heap stands free at ~0.5 s of a 0.8 s lift."""
    lift = (*MID["anchor"], "lift_clearance_mm=40", *LOW)
    free = run_rig(tmp_path / "free", "anchor", *lift, "lift_until=free", shape=1)
    height = run_rig(tmp_path / "height", "anchor", *lift, "lift_until=height", shape=1)
    assert (free["lift_ended_by"], height["lift_ended_by"]) == ("free", "height")
    assert free["heap_free_s"] + 0.1 - 1e-9 <= free["lift_sim_time_s"] < height["lift_sim_time_s"] - 0.1
    assert height["lift_sim_time_s"] == pytest.approx(0.08 / 0.1, abs=0.011)
    assert free["n_clumps"] == pytest.approx(height["n_clumps"], rel=0.05)
    assert free["heap_mass_kg"] == pytest.approx(height["heap_mass_kg"], rel=0.05)
