"""./study export: the calibrated material at validation/point.json in each format, checked against the
config it comes from; the YADE fragment run in YADE, the LIGGGHTS include in LIGGGHTS (skipped
without it); bad input refused with nothing written."""
import csv
import io
import json
import math
import os
import shutil
import subprocess

import numpy as np
import pytest

from bench import crosscheck
from bench.liggghts import GRANULAR_SI
from conftest import ROOT, study
from core import config
from core.names import FACTORS, SURFACES
from physics import clumps, elastic
from physics.rolling_lever import edem_factor

CFG = config.load()
POINT = {"cc_stat": 0.2, "cc_roll": 0.01, "ca_stat": 0.3, "ca_roll": 0.05}
SET = {"lo": {"cc_stat": 0.15, "cc_roll": 0.0, "ca_stat": 0.25, "ca_roll": 0.02},
       "hi": {"cc_stat": 0.25, "cc_roll": 0.02, "ca_stat": 0.35, "ca_roll": 0.08}}
needs_liggghts = pytest.mark.skipif(shutil.which("liggghts") is None,
                                    reason="liggghts (Debian package liggghts) not on PATH: no LIGGGHTS run")


def write_point(root, shape=2, point=POINT, fixed=SET, profile="smoke"):
    """results/<profile>/validation/point.json under `root`, as ./study validate writes it."""
    path = root / profile / "validation" / "point.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"shape": shape, "point": point, "rule": "test: the set's centre", "set": fixed,
                                "config_hash": CFG["_hash"]}))
    return path


def export(root, fmt, *extra):
    """`./study --results root ... export --profile smoke --format fmt`; (CompletedProcess, written file)."""
    out = root / f"material.{fmt}"
    return study("--results", root, *extra, "export", "--profile", "smoke", "--format", fmt, "--out", out), out


def exported(tmp_path, fmt, *extra, **point):
    write_point(tmp_path, **point)
    p, out = export(tmp_path, fmt, *extra)
    assert p.returncode == 0, p.stdout + p.stderr
    return out.read_text()


def steel(ca, surface, kind):
    return min(1.0, ca * CFG["steel_from_acrylic"][f"{surface}_{kind}"])


def expected_pairs():
    """{pair key: value} the validation's auger uses at POINT, from the config itself."""
    p = {**POINT}
    for code, surface in (("cs", "smooth_steel"), ("cp", "steel_plate")):
        p[f"{code}_stat"] = steel(POINT["ca_stat"], surface, "static")
        p[f"{code}_roll"] = steel(POINT["ca_roll"], surface, "rolling")
    for code, pair in (("cc", "corn-corn"), ("ca", "corn-acrylic"), ("cs", "corn-smooth_steel"),
                       ("cp", "corn-steel_plate")):
        p[f"{code}_rest"] = CFG["pairs"][pair]["restitution"]
    return p


def test_json_and_csv_hold_every_value_with_units(tmp_path):
    doc = json.loads(exported(tmp_path, "json"))
    rows = {(r["section"], r["name"]): r for r in doc["rows"]}
    assert doc["source"]["profile"] == "smoke" and doc["source"]["config_hash"] == CFG["_hash"]
    assert doc["source"]["rule"] == "test: the set's centre" and doc["source"]["project"] != ""
    assert doc["set"] == SET
    for key, value in expected_pairs().items():
        assert rows[("pairs", key)]["value"] == pytest.approx(value), key
    for f in FACTORS:
        assert [rows[("set", f"{f}_{end}")]["value"] for end in ("lo", "hi")] == [SET["lo"][f], SET["hi"][f]]
    for name, m in CFG["materials"].items():
        assert rows[("materials", f"{name}_shear_modulus")]["unit"] == "Pa"
        young = 2 * m["shear_modulus_pa"] * (1 + m["poisson"])
        assert rows[("materials", f"{name}_young")]["value"] == pytest.approx(young)
    rho, corn = CFG["materials"]["corn"]["density_kg_m3"], CFG["materials"]["corn"]
    mass = clumps.mass_properties(clumps.template(CFG, 2), rho)["mass_kg"]
    assert rows[("kernel", "clump_mass")]["value"] == pytest.approx(mass, rel=0.01)
    assert rows[("kernel", "sphere2_r")]["value"] == pytest.approx(CFG["clumps"]["2"]["spheres_mm"][1][3])
    assert rows[("lab kernel", "mass_g.mean")]["value"] == CFG["kernel"]["mass_g"][0]
    assert rows[("lab kernel", "height_mm.max")]["unit"] == "mm"
    t_r = elastic.rayleigh_time(2.54e-3, rho, corn["shear_modulus_pa"], corn["poisson"])
    assert rows[("numerics", "dt")]["value"] == pytest.approx(CFG["numerics"]["dt_rayleigh_fraction"] * t_r)
    table = list(csv.DictReader(io.StringIO(exported(tmp_path, "csv"))))
    keys = ("section", "name", "unit")
    assert [[r[k] for k in keys] for r in table] == [[r[k] for k in keys] for r in doc["rows"]]
    assert all(r["unit"] for r in doc["rows"] if isinstance(r["value"], float)), "a number without a unit"


def test_no_set_is_said(tmp_path):
    doc = json.loads(exported(tmp_path, "json", fixed=None))
    assert doc["set"] is None and {"section": "set", "name": "calibrated_set", "value": "none", "unit": "",
                                   "origin": "point.json set = null"} in doc["rows"]
    assert "# calibrated set: none\n" in exported(tmp_path, "yade", fixed=None)


def test_a_point_of_another_config_is_said(tmp_path):
    path = write_point(tmp_path)
    path.write_text(path.read_text().replace(CFG["_hash"], "0123456789ab"))
    p, out = export(tmp_path, "csv")
    assert p.returncode == 0 and "chosen with config 0123456789ab" in p.stderr
    assert "source,point_config_hash,0123456789ab" in out.read_text()


def test_adjusted_density_is_the_profiles(tmp_path, config_copy):
    cfg = config_copy(('particle_density = "table3"', 'particle_density = "adjusted"'))
    (tmp_path / "smoke" / "density").mkdir(parents=True)
    (tmp_path / "smoke" / "density" / "density.json").write_text(json.dumps(
        {"2": {"adjusted_particle_density_kg_m3": 1100.0}}))
    doc = json.loads(exported(tmp_path, "json", "--config", cfg))
    rows = {(r["section"], r["name"]): r["value"] for r in doc["rows"]}
    assert rows[("materials", "corn_density")] == 1100.0
    assert rows[("kernel", "clump_mass")] == pytest.approx(
        clumps.mass_properties(clumps.template(CFG, 2), 1100.0)["mass_kg"], rel=0.01)


def markdown_rows(text, first):
    """Rows (lists of cells) of the Markdown table whose header starts with `first`."""
    lines = text.splitlines()
    start = next(k for k, ln in enumerate(lines) if ln.startswith(f"| {first} |"))
    rows = []
    for ln in lines[start + 2:]:
        if not ln.startswith("|"):
            return rows
        rows.append([c.strip() for c in ln.strip("|").split("|")])
    return rows


@pytest.mark.parametrize("shape", [1, 2])
def test_edem_table_states_the_rolling_conversion(tmp_path, shape):
    text = exported(tmp_path, "edem", shape=shape)
    assert "Hertz-Mindlin (no slip)" in text and "centre of mass" in text
    factor = edem_factor(clumps.template(CFG, shape))
    assert f"mu_r(EDEM) = {factor:.4f} x mu_r(ours)" in " ".join(text.split())
    want = expected_pairs()
    rows = {r[0]: [float(c) for c in r[1:]] for r in markdown_rows(text, "pair")}
    for code, other in zip(("cc", "ca", "cs", "cp"), ("corn", *SURFACES)):
        rest, stat, ours, edem = rows[f"corn - {other}"]
        assert (rest, stat, ours) == pytest.approx((want[f"{code}_rest"], want[f"{code}_stat"], want[f"{code}_roll"]),
                                                   rel=1e-5)
        assert edem == pytest.approx(ours * factor, rel=1e-5)
    mats = {r[0]: [float(c) for c in r[1:]] for r in markdown_rows(text, "material")}
    assert mats["corn"] == pytest.approx([0.4, CFG["materials"]["corn"]["shear_modulus_pa"],
                                          CFG["materials"]["corn"]["density_kg_m3"]])


def test_rolling_lever_factor_against_geometry():
    """1 sphere: the lever is its radius either way. Two equal spheres apart (centres +-a): every
    point of both surfaces is exposed, mean distance from the centre of mass a + r^2 / (3 a)."""
    assert edem_factor(np.array([[0.0, 0.0, 0.0, 4e-3]])) == pytest.approx(1.0)
    r, a = 1.0, 3.0
    assert edem_factor(np.array([[-a, 0, 0, r], [a, 0, 0, r]]), n=100000) == pytest.approx(r / (a + r * r / (3 * a)),
                                                                                           rel=2e-3)
    assert 0.7 < edem_factor(clumps.template(CFG, 2)) < 0.9      # the 2-sphere kernel's COM lever is longer


def matrix(text, name):
    line = next(ln for ln in text.splitlines() if f" {name} peratomtypepair " in ln)
    n, *values = line.split(" peratomtypepair ")[1].split()
    return np.array(values, float).reshape(int(n), int(n))


def test_liggghts_include_maps_as_the_crosscheck(tmp_path):
    text = exported(tmp_path, "liggghts")
    want, t = expected_pairs(), clumps.template(CFG, 2)
    for name, field, lever in (("coefficientFriction", "stat", 1.0), ("coefficientRestitution", "rest", 1.0),
                               ("coefficientRollingFriction", "roll", crosscheck.roll_lever(t))):
        m = matrix(text, name)
        assert m == pytest.approx(m.T)
        assert m[0] == pytest.approx([want[f"cc_{field}"] * lever, *(want[f"{c}_{field}"] for c in ("ca", "cs", "cp"))],
                                     rel=1e-5)
    mats = CFG["materials"]
    young = [elastic.young(mats[n]["shear_modulus_pa"], mats[n]["poisson"]) for n in ("corn", *SURFACES)]
    assert "youngsModulus peratomtype " + " ".join(f"{y:.6g}" for y in young) + "\n" in text
    assert "nspheres 2 " in text and "spheres 0 0 -0.002285 0.004 0 0 0.003745 0.00254 type 1" in text
    assert "wall_spin" in text and "no equivalent" in text and "pair_style gran model hertz" in text


def test_liggghts_refused_with_a_rolling_model_it_lacks(tmp_path, config_copy):
    cfg = config_copy(('rolling_model = "cdt"', 'rolling_model = "edem_standard"'))
    write_point(tmp_path)
    p, out = export(tmp_path, "liggghts", "--config", cfg)
    assert p.returncode == 2 and "numerics.rolling_model" in p.stderr and not out.exists()
    assert "(factor 1)" in " ".join(exported(tmp_path, "edem", "--config", cfg).split())


@needs_liggghts
def test_liggghts_include_loads_in_liggghts(tmp_path):
    """A box with a floor of acrylic (type 2), the include, one kernel inserted at rest and dropped
    for 0.15 s: LIGGGHTS ends normally, the kernel's two spheres are in, its lowest sphere centre comes
    down to the bottom sphere's radius above the floor and no lower (free fall: -10 cm), and bounces;
    LIGGGHTS' mass of the template is the project's."""
    include = tmp_path / "material.in"
    include.write_text(exported(tmp_path, "liggghts"))
    (tmp_path / "in.test").write_text(f"""{GRANULAR_SI}
region domain block -0.03 0.03 -0.03 0.03 -0.005 0.05 units box
create_box 4 domain
neighbor 0.00127 bin
neigh_modify delay 0
include {include.name}
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all wall/gran model hertz tangential history rolling_friction cdt primitive type 2 zplane 0.0
region drop block -0.01 0.01 -0.01 0.01 0.008 0.03 units box
fix ins all insert/pack seed 15485863 distributiontemplate pdd maxattempt 1000 insert_every once &
    overlapcheck yes all_in yes vel constant 0 0 0 region drop particles_in_region 1
compute low all reduce min z
thermo_style custom step atoms c_low
thermo 10
run 4300
""")
    p = subprocess.run(["liggghts", "-in", "in.test", "-log", "log.test", "-echo", "none"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"))
    log = (tmp_path / "log.test").read_text()
    assert p.returncode == 0, log[-2000:] + p.stderr
    rows = [ln.split() for ln in log.splitlines()]
    rows = [r for r in rows if len(r) == 3 and r[0].isdigit() and int(r[0]) > 0]
    assert {int(r[1]) for r in rows} == {2}
    low = [float(r[2]) for r in rows]
    k = int(np.argmin(low))
    bottom = CFG["clumps"]["2"]["spheres_mm"][0][3] * 1e-3
    assert 0.95 * bottom < low[k] < bottom + 0.3e-3 and max(low[k:]) > low[k] + 1e-3
    template_mass = float(log.split(" mass = ", 1)[1].split(",")[0])   # LIGGGHTS' Monte Carlo mass of the template
    rho = CFG["materials"]["corn"]["density_kg_m3"]
    assert template_mass == pytest.approx(clumps.mass_properties(clumps.template(CFG, 2), rho)["mass_kg"], rel=0.01)


def test_yade_fragment_builds_the_material_in_yade(tmp_path):
    """One kernel dropped on an acrylic facet with the fragment's functions (tests/yade/exported_material.py)."""
    fragment = tmp_path / "material_yade.py"
    fragment.write_text(exported(tmp_path, "yade"))
    script = ROOT / "tests" / "yade" / "exported_material.py"
    p = subprocess.run(["yade", "-j1", "-n", "-x", str(script), str(fragment)], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("JSON")]
    assert line, p.stdout + p.stderr
    got, want = json.loads(line[-1][4:]), expected_pairs()
    for name, code in zip(("corn", *SURFACES), ("cc", "ca", "cs", "cp")):
        assert got["friction_angle_rad"][name] == pytest.approx(math.atan(want[f"{code}_stat"]))
        assert got["restitution"][name] == pytest.approx(want[f"{code}_rest"])
    assert got["corn_corn_eta"] == pytest.approx(POINT["cc_roll"])
    rho = CFG["materials"]["corn"]["density_kg_m3"]
    assert got["clump_mass_kg"] == pytest.approx(clumps.mass_properties(clumps.template(CFG, 2), rho)["mass_kg"],
                                                 rel=0.01)
    assert got["member_masses_kg"] == pytest.approx([got["clump_mass_kg"]] * 2)
    c = got["first_contact"]
    assert c is not None, "the kernel never touched the facet"
    assert c["tan_friction"] == pytest.approx(POINT["ca_stat"])
    assert c["max_bend_pl_m"] == pytest.approx(POINT["ca_roll"] * c["member_radius_m"], rel=1e-6)
    assert c["member_radius_m"] == pytest.approx(4e-3)             # the bottom sphere lands first
    assert got["z_m"] > 0.0                                          # resting on the facet, not through it


@pytest.mark.parametrize("point, fixed, field, allowed", [
    ({k: v for k, v in POINT.items() if k != "ca_roll"}, SET, "point.ca_roll", "[0, 0.1]"),
    ({**POINT, "cc_stat": 0.7}, SET, "point.cc_stat", "[0.1, 0.55]"),
    ({**POINT, "cc_roll": "low"}, SET, "point.cc_roll", "[0, 0.1]"),
    (POINT, {"lo": SET["lo"]}, "set.hi", "ca_roll"),
    (POINT, {"lo": SET["hi"], "hi": SET["lo"]}, "set.lo.cc_stat", "<= set.hi.cc_stat"),
])
def test_bad_point_is_refused_naming_the_field(tmp_path, point, fixed, field, allowed):
    write_point(tmp_path, point=point, fixed=fixed)
    p, out = export(tmp_path, "json")
    assert p.returncode == 2, p.stdout + p.stderr
    assert field in p.stderr and allowed in p.stderr
    assert not out.exists() and not list(tmp_path.glob("*.tmp"))


def test_missing_point_or_unknown_format_is_refused(tmp_path):
    p, out = export(tmp_path, "json")
    assert p.returncode == 2 and "point.json" in p.stderr and "run ./study validate first" in p.stderr
    assert not out.exists()
    write_point(tmp_path)
    p, out = export(tmp_path, "abaqus")
    assert p.returncode == 2 and "invalid choice" in p.stderr and not out.exists()
    write_point(tmp_path, shape=3)
    p, out = export(tmp_path, "json")
    assert p.returncode == 2 and "shape" in p.stderr and "[1, 2, 5, 13]" in p.stderr and not out.exists()
