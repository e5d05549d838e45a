"""Auger rig at smoke scale: corn is conveyed when the screw turns, not when it stands;
the steady-flow fit on synthetic series."""
import meshio
import numpy as np
import pytest

from conftest import run_rig
from geometry import auger, export
from measure import massflow
from core import config


def test_turning_screw_conveys_corn_until_steady_and_piles_it(tmp_path):
    """One run (keep_pile = "settled", cap 3 s): it stops once the 4 Hz flow is steady, fitted after the
    first discharge; the 0.02 kg pile is taken as poured, the last (0.05 kg) is closed at its mass (later
    kernels are not added), left to come to rest after the flow and measured at rest."""
    r = run_rig(tmp_path / "a", "auger", "rpm=250", "keep_pile=settled", "time_cap_s=3.0", shape=1)
    t, m = np.array(r["mass_series"]).T
    assert r["mass_discharged_kg"] > 0.1
    assert np.all(np.diff(m) >= 0) and m[-1] > m[len(m) // 2] > 0     # grows with time
    assert r["mass_flow_kg_s"] > 0 and r["capacity_estimate_kg_s"] > r["mass_flow_kg_s"]
    assert r["n_clumps_max"] > 0 and r["scale"]["tube_inner_diameter_mm"] == [100.0, 60.0]
    assert r["steady"] and r["fit_method"] == "steady" and r["t_end_s"] < 2.5
    w0, w1 = r["fit_window_s"]
    assert t[m > 0][0] < w0 and w1 == pytest.approx(t[-1])          # the fit starts after the first discharge
    assert r["mass_flow_kg_s"] == pytest.approx(np.polyfit(t[t >= w0], m[t >= w0], 1)[0])
    poured, settled = r["piles"]["0.02"], r["piles"]["0.05"]
    assert "settled_s" not in poured and 0.0 <= poured["aor_deg"] < 60.0 and poured["n_kernels"] > 0
    assert settled["at_rest_share"] >= 0.99 and settled["settled_s"] > 0
    assert 0.03 < settled["mass_kg"] <= 0.05 * 1.1 < r["mass_discharged_kg"] / 2     # closed at its mass
    assert settled["t_s"] > r["t_end_s"] and r["pile_masses_not_reached_kg"] == []


def test_screw_from_a_users_stl_in_mm_conveys_corn(tmp_path):
    """The screw can come from an STL (here the smoke screw written in mm) instead of the dimensions."""
    cfg = config.load()
    parts, _ = auger.build(config.rig_values(cfg, "auger", "smoke"))
    points, triangles = parts["screw"]
    stl = tmp_path / "screw_mm.stl"
    export.write_mesh(stl, points * 1e3, triangles)
    r = run_rig(tmp_path / "u", "auger", "rpm=250", f"screw_stl={stl}", "stl_scale=0.001", "time_cap_s=0.8", shape=1)
    assert r["mass_discharged_kg"] > 0.01
    used = meshio.read(tmp_path / "u" / "geometry_screw.vtk")
    assert len(used.cells_dict["triangle"]) == len(triangles)
    assert np.abs(used.points).max() == pytest.approx(np.abs(points).max(), rel=1e-6)     # metres again


def test_standing_screw_conveys_nothing(tmp_path):
    r = run_rig(tmp_path / "s", "auger", "rpm=0", "time_cap_s=0.6", shape=1)
    assert r["mass_discharged_kg"] == 0.0 and r["mass_flow_kg_s"] == 0.0


def test_steady_rate_ignores_the_filling_transient():
    t = np.arange(0, 10.01, 0.25)
    m = np.where(t < 2, 0.0, np.where(t < 4, 0.5 * (t - 2) ** 2 / 2, 1.0 + 1.5 * (t - 4)))
    fit = massflow.steady_rate(t, m, 0.5, 0.05)
    assert fit["rate_kg_s"] == pytest.approx(1.5, rel=1e-6) and fit["r2"] == pytest.approx(1.0)
    assert fit["method"] == "steady" and fit["window_s"][0] == pytest.approx(4.0)
    assert massflow.steady_since(t, m, 0.5, 0.05) == pytest.approx(4.0)    # not in the rising transient


def test_steady_rule_holds_only_once_the_rate_settles():
    t = np.arange(0, 3.01, 0.25)
    rising = 0.4 * t ** 2                                           # rate keeps growing: never steady
    fit = massflow.steady_rate(t, rising, 0.5, 0.05)
    assert massflow.steady_since(t, rising, 0.5, 0.05) is None and fit["method"] == "not_steady"
    assert fit["window_s"] == pytest.approx([2.0, 3.0])             # the last two windows
    loose = massflow.steady_since(t, rising, 0.5, 0.5)               # a loose tolerance accepts it
    assert loose is not None and loose < 3.0


def test_resample_reads_like_a_4_hz_scale():
    t = np.linspace(0, 1, 101)
    ticks, m = massflow.resample(t, t * 2.0, 4.0)
    assert ticks.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert m == pytest.approx(ticks * 2.0)


def test_capacity_of_the_paper_auger():
    q = massflow.capacity(0.09, 0.05, 0.1, 250, 771.0)
    assert q == pytest.approx(np.pi / 4 * (0.09 ** 2 - 0.05 ** 2) * 0.1 * 250 / 60 * 771.0)
