"""core.result_schema: results as the YADE scripts write them pass; bad values are named by file and key."""
import copy
import json
import re

import pytest

from core.result_schema import SCHEMAS, BadResult, check, load, measured_sides

PATH = "runs/bucket_s1_p01/result.json"
RUN = {"sim_time_s": 1.25, "steps": 125000, "cpu_s": 61.0, "wall_s": 63.5, "scale": {"length_mm": [600, 200]},
       "profile": "smoke", "shape": 2, "derived": {"dt_s": 1e-5, "clump_principal_inertia_kg_m2": [1e-9, 2e-9, 3e-9]},
       "versions": {"python": "3.11.2", "yade": "2023.02a"}, "run_token": "0123abcd"}
FILL = {"fill_mass_kg": 0.41, "fill_height_mm": 49.6, "fill_bulk_density_kg_m3": 731.0, "fill_stopped_by": "ke",
        "fill_sim_time_s": 0.6, "n_clumps_filled": 1400}
GOOD = {   # transcribed from yade_scripts/*.py (RUN.finish / measure) and bed.stop_if_fill_only, density.py
    "drop": {"target": "acrylic", "pair": "ca", "restitution": 0.52, "restitution_velocity": 0.55,
             "restitution_expected": 0.5, "relative_error": 0.04, "drop_height_mm": 300.0,
             "rebound_height_mm": 81.1, "impact_speed_m_s": 2.43},
    "roll": {"target": "steel_plate", "mu_r": 0.05, "launch_speed_m_s": 0.2, "distance_mm": 57.0,
             "distance_predicted_mm": 57.1, "distance_ratio": 0.998, "stopped": True, "decel_m_s2": 0.35,
             "decel_predicted_m_s2": 0.35, "decel_ratio": 1.0, "max_slip_m_s": 1e-4, "stop_time_s": 0.57,
             "ang_decel_rad_s2": 87.5, "ang_decel_predicted_rad_s2": 87.5, "rolling_model": "cdt", "levers_mm": [4.0],
             "contact_loads_n": [0.0034], "com_to_line_mm": 4.0},
    "slide": {"target": "acrylic", "incline_deg": 10.0, "mu_s": 0.3, "friction_angle_deg": 16.7,
              "displacement_mm": 0.0, "slid": False, "accel_m_s2": 0.0, "accel_predicted_m_s2": 0.0, "spin_rad_s": 0.0},
    "bucket": {"aor_deg": 24.5, "aor_fit_r2": 0.98, "aor_fit_method": "flank", "aor_plateau_cells": 3,
               "flank_cells": 12, "flank_len_kernels": 7.5, "flank_too_short": False, "flank_reason": None,
               "mse_mm2": 12.0, "profile_x_mm": [2.5, 7.5, 12.5], "profile_h_mm": [40.0, 30.0, 20.0],
               "profile_lab_mm": [41.0, 29.0, 21.0], **FILL, "n_clumps": 900, "mass_in_box_kg": 0.26,
               "mass_discharged_kg": 0.15, "discharge_stopped_by": "ke", "discharge_sim_time_s": 1.5,
               "discharge_series": [[0.1, 0.2, 0.01, 3.0], [0.2, 0.1, 0.05, 1.0]]},
    "anchor": {"aor_deg": 27.0, "aor_positions_deg": [26.0, 27.5, 27.0, 27.5], "aor_fit_methods": ["flank"] * 4,
               "saturated": False, "saturation_reason": None, "apex_height_mm": 30.0, "available_mm": 60.0,
               "flank_len_kernels": 3.5,
               "mse_deg2": 4.1, "heap_mass_kg": 0.05, "n_clumps": 180, **FILL, "lift_sim_time_s": 0.8,
               "lift_ended_by": "free", "heap_free_s": 0.7, "heap_stopped_by": "time_cap"},
    "auger": {"rpm": 250, "mass_flow_kg_s": 1.9, "mass_flow_r2": 0.99, "fit_window_s": [0.4, 1.0],
              "fit_method": "steady", "steady": True,
              "steady_rule": "steady when ...", "t_end_s": 1.0, "mass_series": [[0.0, 0.0], [0.25, 0.3]], "mass_discharged_kg": 1.2,
              "pile_aor_deg": {"0.5": 23.0, "1": None},
              "piles": {"0.5": {"t_s": 0.6, "aor_deg": 23.0, "height_m": 0.03, "base_radius_m": 0.07,
                                "n_kernels": 2000, "file": "pile_0.5.vtk"},
                        "1": {"t_s": 0.9, "aor_deg": None, "n_kernels": 0, "file": None}},
              "pile_snapshots": {"0.5": "pile_0.5.vtk"}, "pile_masses_not_reached_kg": [2.0], "n_clumps_max": 5000,
              "capacity_estimate_kg_s": 2.5, "capacity_bulk_density_kg_m3": 731.0, "volumetric_efficiency": 0.76,
              "swept_volume_per_turn_m3": 1e-4, "facets": {"screw": 4000, "tube": 800}},
    "pile": {"mass_flow_kg_s": 0.31, "mass_flow_r2": 0.998, "fit_window_s": [0.37, 1.12], "fit_method": "steady",
             "stream_flow_kg_s": 0.30, "flow_ratio": 1.04, "auger_flow_kg_s": 0.3, "stream_rpm": None,
             "mass_series": [[0.02, 0.0], [0.07, 0.01]], "inserted_series": [[0.02, 0.006], [0.04, 0.012]],
             "pile_aor_deg": {"0.1": 11.5, "0.2": 27.0},
             "piles": {m: {"t_s": 0.7, "aor_deg": 27.0, "angles_deg": [26.0, 27.0, 28.0, 27.0], "heap": True,
                           "heap_sides": [True] * 4, "drop_kernels": [3.2, 3.6, 3.8, 4.0], "fit_methods": ["flank"] * 4,
                           "height_m": 0.05, "apex_xy_m": [0.01, 0.02], "ring_aor_deg": 30.1, "base_radius_m": 0.1,
                           "n_kernels": 557, "mass_kg": 0.19, "on_plate_kg": 0.2, "inserted_kg": 0.21, "n_frozen": 0,
                           "file": f"pile_{m}.vtk", "checkpoint": f"checkpoint_{m}kg.npz"} for m in ("0.1", "0.2")},
             "pile_masses_not_reached_kg": [], "measured": "as poured", "replay_rule": "the record cycled; ...",
             "passes": 6, "kernels_waited": 0, "kernels_dropped": 0, "inserted_kg": 0.31, "on_plate_kg": 0.3,
             "lost_kg": 0.0, "pour_time_s": 1.14, "n_clumps": 900, "n_frozen_max": 0, "resumed_from_s": None,
             "cpu_s_total": 8.5, "stream_fingerprint": "06e3a04229ef25a8"},
    "fill": {**FILL, "fill_file": "/x/results/smoke/fills/bucket_s2_fill/fill.npz"},
    "density": {**FILL, "particle_density_kg_m3": 1260.0},
    "any": {},                                               # a run of a script without a schema (bench)
}


def good(rig):
    return copy.deepcopy({**GOOD[rig], **RUN})


def bad(rig, change):
    """The message check() raises for a good `rig` result after change(result)."""
    result = good(rig)
    change(result)
    with pytest.raises(BadResult) as e:
        check(rig, result, PATH)
    return str(e.value)


@pytest.mark.parametrize("rig", sorted(SCHEMAS))
def test_good_results_pass(rig):
    assert check(rig, good(rig), PATH)["run_token"] == "0123abcd"


def test_optional_values_may_be_null():
    for key in ("distance_predicted_mm", "distance_ratio", "decel_ratio"):      # mu_r = 0: never stops
        check("roll", dict(good("roll"), **{key: None}), PATH)
    check("auger", dict(good("auger"), volumetric_efficiency=None), PATH)


def test_a_string_for_a_number_names_path_and_key():
    assert bad("bucket", lambda r: r.update(aor_deg="abc")) == f"{PATH}: aor_deg = 'abc': an angle in [0, 90] deg required"


@pytest.mark.parametrize("value", [float("nan"), float("inf"), True, None])
def test_nan_inf_bool_and_null_are_not_numbers(value):
    assert bad("anchor", lambda r: r.update(aor_deg=value)).startswith(f"{PATH}: aor_deg = {value!r}:")


def test_missing_key():
    assert bad("bucket", lambda r: r.pop("mse_mm2")) == f"{PATH}: mse_mm2 missing (a finite number >= 0 required)"
    assert "run_token missing" in bad("drop", lambda r: r.pop("run_token"))


def test_bad_items_inside_lists_and_objects_are_named():
    assert bad("bucket", lambda r: r["profile_h_mm"].__setitem__(1, float("nan"))) == \
        f"{PATH}: profile_h_mm[1] = nan: a finite number >= 0 required"
    assert "discharge_series[0][2] = 'x'" in bad("bucket", lambda r: r["discharge_series"][0].__setitem__(2, "x"))
    assert "piles['0.5'].t_s = True" in bad("auger", lambda r: r["piles"]["0.5"].update(t_s=True))
    assert "pile_aor_deg['0.5'] = 'flat'" in bad("auger", lambda r: r["pile_aor_deg"].update({"0.5": "flat"}))
    assert "aor_fit_methods[3] = 1" in bad("anchor", lambda r: r["aor_fit_methods"].__setitem__(3, 1))


def test_nan_anywhere_else_fails():
    assert "derived['dt_s'] = inf" in bad("slide", lambda r: r["derived"].update(dt_s=float("inf")))
    assert "extra[0] = nan" in bad("drop", lambda r: r.update(extra=[float("nan")]))


def test_wrong_types():
    assert "n_clumps = 3.5: an integer required" in bad("anchor", lambda r: r.update(n_clumps=3.5))
    assert "stopped = 1: true or false required" in bad("roll", lambda r: r.update(stopped=1))
    assert "profile_x_mm = 2.5: a list required" in bad("bucket", lambda r: r.update(profile_x_mm=2.5))


def test_load(tmp_path):
    path = tmp_path / "result.json"
    path.write_text(json.dumps(good("auger")))
    assert load("auger", path)["rpm"] == 250
    path.write_text(json.dumps(dict(good("auger"), mass_flow_kg_s=float("nan"))))     # json writes NaN
    with pytest.raises(BadResult, match="mass_flow_kg_s = nan"):
        load("auger", path)
    path.write_text('{"rpm": 250,')
    with pytest.raises(BadResult, match=re.escape(f"{path}: not valid JSON")):
        load("auger", path)
    path.write_text("[1, 2]")
    with pytest.raises(BadResult, match="a JSON object required, not list"):
        load("auger", path)


@pytest.mark.parametrize("rig, change, named", [
    ("bucket", {"aor_deg": -45.0}, "aor_deg = -45.0: an angle in [0, 90] deg required"),
    ("bucket", {"aor_deg": 1e300}, "aor_deg = 1e+300: an angle in [0, 90] deg required"),
    ("anchor", {"aor_deg": 95.0}, "aor_deg = 95.0: an angle in [0, 90] deg required"),
    ("anchor", {"aor_positions_deg": [26.0, 95.0, 27.0, 27.5]}, "aor_positions_deg[1] = 95.0: an angle in [0, 90]"),
    ("anchor", {"mse_deg2": -1.0}, "mse_deg2 = -1.0: a finite number >= 0 required"),
    ("bucket", {"mse_mm2": -1.0}, "mse_mm2 = -1.0: a finite number >= 0 required"),
    ("bucket", {"mass_in_box_kg": -0.2}, "mass_in_box_kg = -0.2: a finite number >= 0 required"),
    ("anchor", {"heap_mass_kg": -0.01}, "heap_mass_kg = -0.01: a finite number >= 0 required"),
    ("auger", {"mass_discharged_kg": -1.0}, "mass_discharged_kg = -1.0: a finite number >= 0 required"),
    ("auger", {"pile_aor_deg": {"0.5": 91.0}}, "pile_aor_deg['0.5'] = 91.0: an angle in [0, 90] deg or null required"),
    ("anchor", {"aor_positions_deg": [26.0, 27.5]}, "aor_positions_deg = [26.0, 27.5]: a list of 4 items"),
    ("anchor", {"aor_fit_methods": ["flank", "flank"]}, "aor_fit_methods = ['flank', 'flank']: a list of 4 items"),
    ("bucket", {"mass_discharged_kg": 0.0}, "aor_deg = 24.5: an angle only with kernels discharged"),
    ("anchor", {"aor_fit_methods": ["flat"] * 4}, "at least one side measured"),
])
def test_results_outside_their_physical_range_are_named(rig, change, named):
    assert named in bad(rig, lambda r: r.update(change))


def test_an_anchor_side_that_fell_back_to_the_default_angle_is_not_measured():
    result = dict(good("anchor"), aor_fit_methods=["flank", "flat", "all_cells", "flank"])
    assert check("anchor", result, PATH) and measured_sides(result) == [(1, 26.0), (3, 27.0), (4, 27.5)]
