"""The contact model against physics: restitution from a drop, the
constant-torque rolling law, Coulomb sliding on an incline (real YADE runs)."""
import json
import math
import subprocess

import pytest

from conftest import ROOT, run_rig, study
from core import config
from physics import clumps
from runs import folder, launch
from core.params import child_input

CFG = config.load()


def yade_json(script, run_dir, rig, all_clumps=False, cfg=CFG, **explicit):
    """Run tests/yade/<script> under YADE in `run_dir`, prepared as a `rig` run of config `cfg` with
    `explicit` parameters (all clump templates in its set-up with `all_clumps`); return the JSON it
    prints last."""
    doc = child_input(cfg, rig, {"profile": "smoke", **explicit}, "t")
    if all_clumps:
        doc["setup"]["clumps_mm"] = {s: c["spheres_mm"] for s, c in CFG["clumps"].items()}
    folder.prepare(run_dir, doc)
    p = subprocess.run(["yade", "-j1", "-n", "-x", str(ROOT / "tests" / "yade" / script)], cwd=run_dir,
                       capture_output=True, text=True, env=launch.child_env(), timeout=300)
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("JSON")]
    assert line, p.stdout + p.stderr
    return json.loads(line[-1][4:])


def test_yade_clump_mass_counts_overlaps_once(tmp_path):
    got = yade_json("clump_props.py", tmp_path, "drop", all_clumps=True)
    rho = CFG["materials"]["corn"]["density_kg_m3"]
    for shape, g in got.items():
        mp = clumps.mass_properties(clumps.template(CFG, int(shape)), rho)
        assert g["mass_kg"] == pytest.approx(mp["mass_kg"], rel=0.01)
        assert g["inertia_kg_m2"] == pytest.approx(mp["principal_inertia_kg_m2"], rel=0.02)
        # members carry the clump mass so that contact damping uses the particle mass
        assert g["member_masses_kg"] == pytest.approx([g["mass_kg"]] * len(g["member_masses_kg"]))


@pytest.mark.parametrize("shape", [1, 2, 5])
def test_drop_on_acrylic_gives_back_restitution(tmp_path, shape):
    r = run_rig(tmp_path / "d", "drop", shape=shape)
    assert r["restitution_expected"] == CFG["pairs"]["corn-acrylic"]["restitution"]
    assert r["restitution"] == pytest.approx(r["restitution_expected"], rel=0.10)
    assert r["drop_height_mm"] == pytest.approx(200.0, abs=1.0)


def test_drop_on_corn_bed_gives_back_corn_restitution(tmp_path):
    r = run_rig(tmp_path / "d", "drop", "target=bed")
    assert r["pair"] == "cc"
    assert r["restitution"] == pytest.approx(CFG["pairs"]["corn-corn"]["restitution"], rel=0.10)


def test_drop_restitution_is_per_pair(tmp_path):
    """Changing one pair's restitution changes only that surface's rebound."""
    steel = run_rig(tmp_path / "s", "drop", "target=steel_plate", "cp_rest=0.4")
    acrylic = run_rig(tmp_path / "a", "drop", "target=acrylic", "cp_rest=0.4")
    assert steel["restitution"] == pytest.approx(0.4, rel=0.10)
    assert acrylic["restitution"] == pytest.approx(CFG["pairs"]["corn-acrylic"]["restitution"], rel=0.10)


def test_rolling_follows_constant_torque_for_two_pairs(tmp_path):
    a = run_rig(tmp_path / "a", "roll", "target=acrylic", "ca_roll=0.1")
    b = run_rig(tmp_path / "b", "roll", "target=steel_plate", "cp_roll=0.03")
    g = CFG["numerics"]["gravity_m_s2"]
    for r, mu_r in ((a, 0.1), (b, 0.03)):
        assert r["stopped"]
        assert r["decel_m_s2"] == pytest.approx(5 / 7 * mu_r * g, rel=0.02)       # measured: within 0.1 %
        assert r["distance_ratio"] == pytest.approx(1.0, abs=0.02)
        assert r["max_slip_m_s"] < 0.01 * r["launch_speed_m_s"]      # rolling, not sliding
    assert b["distance_mm"] > 2.5 * a["distance_mm"]


ROLL_2 = ("ca_roll=0.1", "launch_speed_m_s=0.05", "settle_s=0.3")   # slow: it rolls in a ~15 mm circle


@pytest.mark.parametrize("shape", [1, 2])
def test_rolling_lever_follows_each_models_analytic_deceleration(tmp_path, config_copy, shape):
    """alpha = mu_r sum Fn_k R_k / I_line about the contact line, with R_k the touching sphere's radius
    (cdt) or the distance from the contact point to the kernel's centre of mass (edem_standard).
    A sphere has one lever either way (5/7 mu_r g); the 2-sphere kernel lying on both spheres has
    other levers, so EDEM's convention brakes it harder."""
    edem = config_copy(('rolling_model = "cdt"', 'rolling_model = "edem_standard"'))
    runs = {}
    for model, cfg_args in (("cdt", ()), ("edem_standard", ("--config", edem))):
        out = tmp_path / model
        p = study(*cfg_args, "run-one", "roll", "--profile", "smoke", "--shape", shape, "--out", out,
                  *[a for s in ROLL_2 for a in ("--set", s)])
        assert p.returncode == 0, p.stdout + p.stderr
        r = runs[model] = json.loads((out / "result.json").read_text())
        assert r["rolling_model"] == model and r["stopped"]
        assert r["ang_decel_rad_s2"] == pytest.approx(r["ang_decel_predicted_rad_s2"], rel=0.02)  # measured: 0.2-0.4 %
        assert r["decel_ratio"] == pytest.approx(1.0, abs=0.02) and r["distance_ratio"] == pytest.approx(1.0, abs=0.02)
        assert r["max_slip_m_s"] < 0.02 * r["launch_speed_m_s"]      # rolling, not sliding
    radii = sorted(s[3] for s in CFG["clumps"][str(shape)]["spheres_mm"])
    assert sorted(runs["cdt"]["levers_mm"]) == pytest.approx(radii)
    ratio = runs["edem_standard"]["ang_decel_rad_s2"] / runs["cdt"]["ang_decel_rad_s2"]
    if shape == 1:
        g = CFG["numerics"]["gravity_m_s2"]
        assert runs["edem_standard"]["decel_m_s2"] == pytest.approx(5 / 7 * 0.1 * g, rel=0.02)
        assert ratio == pytest.approx(1.0, abs=0.01)
    else:                                 # measured: levers 3.89 / 5.97 mm against 4.0 / 2.54, ratio 1.15
        assert sorted(runs["edem_standard"]["levers_mm"]) != pytest.approx(radii, abs=0.1)
        assert ratio > 1.1


def test_zero_rolling_friction_means_free_rolling(tmp_path):
    """mu_r = 0 must switch the moment off (YADE reads a zero cap as 'no cap')."""
    r = run_rig(tmp_path / "z", "roll", "ca_roll=0", "duration_cap_s=0.5")
    assert not r["stopped"]
    assert abs(r["decel_m_s2"]) < 0.01


@pytest.mark.parametrize("target, key", [("acrylic", "ca_stat"), ("steel_plate", "cp_stat")])
def test_incline_stays_below_and_slides_above_friction_angle(tmp_path, target, key):
    mu = CFG["pairs"][{"ca_stat": "corn-acrylic", "cp_stat": "corn-steel_plate"}[key]]["static"]
    phi = math.degrees(math.atan(mu))
    below = run_rig(tmp_path / "b", "slide", f"target={target}", f"incline_deg={phi - 2:.3f}")
    above = run_rig(tmp_path / "a", "slide", f"target={target}", f"incline_deg={phi + 2:.3f}")
    assert not below["slid"] and below["displacement_mm"] < 0.5
    assert above["slid"] and above["displacement_mm"] > 10
    theta, g = math.radians(phi + 2), CFG["numerics"]["gravity_m_s2"]
    assert above["accel_m_s2"] == pytest.approx(g * (math.sin(theta) - mu * math.cos(theta)), rel=0.02)


def test_two_wall_surfaces_keep_their_own_rolling_friction(tmp_path):
    """The second surface's mu_r goes through the per-step hook; both must follow 5/7 mu_r g."""
    got = yade_json("two_surfaces.py", tmp_path, "roll", cp_roll=0.03, ca_roll=0.1)
    g = CFG["numerics"]["gravity_m_s2"]
    assert got["hooked"] == {"steel_plate": 0.03} and "PyRunner" in got["engines"]
    assert got["decel_m_s2"]["acrylic"] == pytest.approx(5 / 7 * 0.1 * g, rel=0.05)
    assert got["decel_m_s2"]["steel_plate"] == pytest.approx(5 / 7 * 0.03 * g, rel=0.05)


def test_rolling_at_a_turning_wall_opposes_the_spin_wall_spin_names(tmp_path, config_copy):
    """wall_spin = "relative": a still kernel on a turning wall is twisted as much as a spinning
    kernel on a still wall (the law sees the spin relative to the wall); "own": only the kernel's own
    spin counts (EDEM's standard model, LIGGGHTS' cdt at walls), so the still kernel feels nothing.
    On a still wall the two agree. The moment grows elastically by kr W dt per step (below its cap)."""
    own = config.load(config_copy(('wall_spin = "relative"', 'wall_spin = "own"')))
    for spin, cfg in (("relative", CFG), ("own", own)):
        got = yade_json("turning_wall.py", tmp_path / spin, "roll", cfg=cfg, ca_roll=1.0)
        assert got["wall_spin"] == spin and ("PyRunner" in got["engines"]) == (spin == "own")
        grown = got["kr_n_m_per_rad"] * got["spin_rad_s"] * got["dt_s"] * got["steps"]
        turning, static = (got["moment_n_m"][k] for k in ("turning", "static"))
        assert static[0] == pytest.approx(-grown, rel=0.02) and abs(static[1]) + abs(static[2]) < 1e-3 * grown
        if spin == "relative":                                        # measured: 0.95 grown (the plate tilts)
            assert turning[0] == pytest.approx(grown, rel=0.1)       # the wall's spin, seen from the kernel
        else:
            assert abs(turning[0]) < 0.02 * grown
