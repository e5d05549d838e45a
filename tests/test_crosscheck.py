"""bench.crosscheck: the YADE grain auger in LIGGGHTS, from the same run document.

The input script is checked without LIGGGHTS; the short smoke-auger runs need the Debian
`liggghts` package (skipped without it); without it on PATH run_auger returns None."""
import shutil

import numpy as np
import pytest

from bench import crosscheck
from core import config
from core.params import child_input
from physics import elastic

needs_liggghts = pytest.mark.skipif(shutil.which("liggghts") is None,
                                    reason="liggghts (Debian package liggghts) not on PATH: no LIGGGHTS run")
CONVEY_S = 0.4        # [s] the smoke auger's first kernel is out at ~0.22 s (measured: 0.013 kg by 0.4 s, ~3 CPU s)
RESULT_KEYS = {"rpm", "mass_flow_kg_s", "mass_flow_r2", "fit_window_s", "fit_method", "mass_series",
               "mass_discharged_kg", "n_clumps_max", "volumetric_efficiency", "capacity_estimate_kg_s", "cpu_s",
               "wall_s", "dt_s", "clump_mass_kg", "liggghts_version", "input"}


@pytest.fixture(scope="module")
def cfg():
    return config.load()


def smoke_doc(cfg, **extra):
    """Run document of the smoke auger, 2-sphere kernels, kernels removed once counted."""
    return child_input(cfg, "auger", {"shape": 2, "profile": "smoke", "time_cap_s": 0.3, "keep_pile": "no", **extra},
                       "t")


def matrix(text, name):
    """The peratomtypepair matrix of property `name` in an input script, as an (n, n) array."""
    line = next(ln for ln in text.splitlines() if f" {name} peratomtypepair " in ln)
    n, *values = line.split(" peratomtypepair ")[1].split()
    return np.array(values, float).reshape(int(n), int(n))


def test_input_script_mirrors_the_rig(cfg):
    doc = smoke_doc(cfg)
    p, mats = doc["params"], doc["setup"]["materials"]
    rig = crosscheck.derive(doc)
    text = crosscheck.input_script(doc, rig)
    assert f"move/mesh mesh screw rotate origin 0 0 0 axis -1 0 0 period {60 / p['rpm']:.9g}\n" in text
    assert "create_box 3 domain" in text and "meshes screw tube hopper plate" in text
    for part, atom_type in (("screw", 2), ("tube", 2), ("hopper", 2), ("plate", 3)):
        assert f"fix {part} all mesh/surface file auger_{part}.stl type {atom_type}\n" in text
    names = ("corn", "smooth_steel", "steel_plate")
    young = [elastic.young(mats[n]["shear_modulus_pa"], mats[n]["poisson"]) for n in names]
    assert "youngsModulus peratomtype " + " ".join(f"{y:.6g}" for y in young) + "\n" in text
    assert "poissonsRatio peratomtype 0.4 0.3 0.3\n" in text
    lever = crosscheck.roll_lever(rig["template"])
    for name, field, corn_corn in (("coefficientFriction", "stat", p["cc_stat"]),
                                   ("coefficientRestitution", "rest", p["cc_rest"]),
                                   ("coefficientRollingFriction", "roll", p["cc_roll"] * lever)):
        m = matrix(text, name)
        assert m == pytest.approx(m.T)
        assert m[0] == pytest.approx([corn_corn, p[f"cs_{field}"], p[f"cp_{field}"]], rel=1e-5)
    assert f"density constant {p['density_kg_m3']:.6g} " in text
    t_r = elastic.rayleigh_time(2.54e-3, p["density_kg_m3"], mats["corn"]["shear_modulus_pa"], mats["corn"]["poisson"])
    assert rig["dt"] == pytest.approx(p["dt_rayleigh_fraction"] * t_r)
    assert f"timestep {rig['dt']:.9g}\n" in text
    assert "massflow/mesh mesh outlet vec_side 1 0 0 count once" in text


def test_rolling_lever_gives_yades_cap():
    """YADE's sphere-sphere cap uses (r1 + r2) / 2, LIGGGHTS' cdt r1 r2 / (r1 + r2): x2 for equal radii."""
    assert crosscheck.roll_lever(np.array([[0, 0, 0, 4e-3]])) == pytest.approx(2.0)
    two = crosscheck.roll_lever(np.array([[0, 0, -2.285e-3, 4e-3], [0, 0, 3.745e-3, 2.54e-3]]))
    assert 2.0 < two < (4 + 2.54) ** 2 / (2 * 4 * 2.54)


def test_screw_at_rest_has_no_move_mesh(cfg):
    doc = smoke_doc(cfg, rpm=0.0)
    assert "move/mesh" not in crosscheck.input_script(doc, crosscheck.derive(doc))


def test_none_without_liggghts(cfg, tmp_path, monkeypatch):
    monkeypatch.setattr(crosscheck.shutil, "which", lambda name: None)
    assert crosscheck.run_auger(smoke_doc(cfg), tmp_path / "run") is None
    assert not (tmp_path / "run").exists()


def test_refuses_kept_piles(cfg, tmp_path):
    with pytest.raises(ValueError, match="keep_pile"):
        crosscheck.run_auger(smoke_doc(cfg, keep_pile="yes"), tmp_path)


@pytest.fixture
def fake_liggghts(tmp_path, monkeypatch):
    """Factory: a `liggghts` on PATH that runs the given shell body in the run folder."""
    def make(body):
        exe = tmp_path / "bin" / "liggghts"
        exe.parent.mkdir()
        exe.write_text(f"#!/bin/sh\n{body}\n")
        exe.chmod(0o755)
        monkeypatch.setenv("PATH", f"{exe.parent}:/usr/bin:/bin")
    return make


def test_failure_raises_with_the_log_tail(cfg, tmp_path, fake_liggghts):
    fake_liggghts('echo "ERROR: mesh lost" > log.liggghts; exit 1')
    with pytest.raises(RuntimeError, match="rc 1(.|\n)*ERROR: mesh lost"):
        crosscheck.run_auger(smoke_doc(cfg), tmp_path / "run")


def test_killed_on_timeout(cfg, tmp_path, fake_liggghts):
    fake_liggghts("exec sleep 30")
    with pytest.raises(RuntimeError, match="killed after 0.5 s"):
        crosscheck.run_auger(smoke_doc(cfg), tmp_path / "run", timeout=0.5)


@pytest.fixture(scope="module")
def conveyed(cfg, tmp_path_factory):
    """The smoke auger run for CONVEY_S in LIGGGHTS, and its document."""
    doc = smoke_doc(cfg, time_cap_s=CONVEY_S)
    return doc, crosscheck.run_auger(doc, tmp_path_factory.mktemp("auger"), timeout=600)


@needs_liggghts
def test_smoke_auger_conveys(conveyed):
    doc, r = conveyed
    p = doc["params"]
    assert RESULT_KEYS <= r.keys()
    assert "3.8" in r["liggghts_version"] and r["cpu_s"] > 0 and r["dt_s"] > 0
    t, m = np.array(r["mass_series"]).T
    assert np.diff(t) == pytest.approx(1 / p["sample_hz"])
    assert (np.diff(m) >= 0).all()
    assert r["mass_discharged_kg"] > 0 and r["mass_discharged_kg"] >= m[-1]
    assert r["t_end_s"] >= CONVEY_S - 1e-9
    assert r["mass_discharged_kg"] > r["clump_mass_kg"] and r["n_clumps_max"] > 0
    assert r["capacity_estimate_kg_s"] > 0


@needs_liggghts
def test_screw_at_rest_conveys_nothing(cfg, tmp_path):
    r = crosscheck.run_auger(smoke_doc(cfg, time_cap_s=CONVEY_S, rpm=0.0), tmp_path, timeout=600)
    assert r["mass_discharged_kg"] == 0 and r["n_clumps_max"] > 0
    assert r["volumetric_efficiency"] is None


def test_a_one_sphere_kernel_is_a_plain_integrated_sphere(cfg):
    """LIGGGHTS refuses a multisphere of one sphere: the 1-sphere kernel is a sphere with its own integrator."""
    doc = smoke_doc(cfg, shape=1)
    text = crosscheck.input_script(doc, crosscheck.derive(doc))
    radius = doc["setup"]["clumps_mm"]["1"][0][3] * 1e-3
    assert f"particletemplate/sphere {crosscheck.seeds(1)[0]}" in text and f"radius constant {radius:.6g}" in text
    assert "fix integrate all nve/sphere" in text
    assert "multisphere" not in text


def test_the_run_seed_seeds_liggghts(cfg):
    """Two seeds must give two different LIGGGHTS runs, or the crosscheck's scatter would be zero."""
    a, b = crosscheck.seeds(1), crosscheck.seeds(2)
    assert max(crosscheck.seeds(20190101) + crosscheck.seeds(699_999)) < 2 ** 31 - 1     # LIGGGHTS: below INT_MAX
    assert len(set(a + b)) == 6 and min(a + b) > 10000
    assert all(all(n % d for d in range(2, int(n ** 0.5) + 1)) for n in a + b)       # primes
    texts = [crosscheck.input_script(d, crosscheck.derive(d)) for d in (smoke_doc(cfg, seed=1), smoke_doc(cfg, seed=2))]
    assert f"insert/rate/region seed {a[2]} " in texts[0] and f"insert/rate/region seed {b[2]} " in texts[1]
