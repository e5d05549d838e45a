"""Config validation and bad-input handling of the CLI."""
import pytest

from conftest import study


def test_shipped_config_is_valid():
    for profile in ("smoke", "quick", "paper"):
        p = study("check-config", "--profile", profile)
        assert p.returncode == 0, p.stderr
        assert "config OK" in p.stdout


BAD = {
    "unknown key": (("gravity_m_s2 = 9.81", "gravity_m_s2 = 9.81\ngravty = 1.0"), "numerics.gravty", "no such key"),
    "friction above 1": (("[pairs.corn-acrylic]\nsource = \"T2 (calibrated); measured e from §Corn physical properties\"\nstatic = 0.145",
                          "[pairs.corn-acrylic]\nsource = \"x\"\nstatic = 1.45"), "pairs.corn-acrylic.static", "[0, 1]"),
    "negative radius": (("[[0.0, 0.0, 0.0, 4.0]]", "[[0.0, 0.0, 0.0, -4.0]]"), "clumps.1.spheres_mm[0][3] (radius_mm)", "(0, inf]"),
    "missing pair": (("[pairs.corn-steel_plate]", "[pairs.corn-steel_platx]"), "pairs.corn-steel_plate", "required"),
    "wrong type": (("doe_points = 8", "doe_points = \"eight\""), "profiles.quick.doe_points", "integer"),
    "p_enter above p_leave": (("p_enter = 0.05", "p_enter = 0.5"), "analysis.p_enter", "p_leave"),
    "fill above rig": (("fill_height_mm = 100.0, time_cap_s = 3.0", "fill_height_mm = 300.0, time_cap_s = 3.0"),
                       "profiles.quick.bucket.fill_height_mm", "rig height"),
}
BAD["unknown rolling model"] = (('rolling_model = "cdt"', 'rolling_model = "edem"'), "numerics.rolling_model",
                                "one of ['cdt', 'edem_standard']")
QUICK_BUCKET = "bucket = { length_mm = 125.0,"
BAD["bucket not whole cells"] = ((QUICK_BUCKET, "bucket = { length_mm = 123.0,"), "profiles.quick.bucket.length_mm",
                                 "whole number of cell_mm")
BAD["a profile's pile mass below 0"] = (("pile = { pile_masses_kg = [0.02, 0.05] }", "pile = { pile_masses_kg = [0.02, -0.05] }"),
                                       "profiles.smoke.pile.pile_masses_kg[1]", "(0, inf]")
BAD["bucket longer than the lab's"] = ((QUICK_BUCKET, "bucket = { length_mm = 300.0,"),
                                       "profiles.quick.bucket.length_mm", "lab profile")


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_config_is_named(case, config_copy):
    replacement, key, allowed = BAD[case]
    path = config_copy(replacement)
    p = study("--config", path, "check-config")
    assert p.returncode == 2, p.stdout + p.stderr
    assert key in p.stderr and allowed in p.stderr, p.stderr


@pytest.mark.parametrize("sets, key", [
    (["cc_stat=1.5"], "cc_stat"),
    (["cc_roll=-0.1"], "cc_roll"),
    (["cc_stat=abc"], "cc_stat"),
    (["no_such_knob=1"], "no_such_knob"),
    (["target=glass"], "target"),
    (["broken"], "--set"),
    (["length_mm=62"], "length_mm"),
    (["fill_height_mm=500"], "fill_height_mm"),
])
def test_bad_run_parameters_write_nothing(tmp_path, sets, key):
    out = tmp_path / "run"
    rig = "bucket" if "_mm" in sets[0] else "drop"
    args = ["run-one", rig, "--profile", "smoke", "--out", out]
    for s in sets:
        args += ["--set", s]
    p = study(*args)
    assert p.returncode == 2, p.stdout + p.stderr
    assert key in p.stderr
    assert not out.exists()


def test_unknown_shape_is_rejected(tmp_path):
    p = study("run-one", "drop", "--shape", "3", "--out", tmp_path / "r")
    assert p.returncode == 2 and "shape" in p.stderr and "[1, 2, 5, 13]" in p.stderr


@pytest.mark.parametrize("args, named", [
    (["crosscheck", "auger", "--rpm", "-5"], "rpm = -5.0: allowed a number in [0, inf]"),
    (["crosscheck", "auger", "--set", "steady_tol=2"], "steady_tol"),
    (["crosscheck", "auger", "--shape", "7"], "[1, 2, 5, 13]"),
    (["auger-assumptions", "--shape", "9"], "[1, 2, 5, 13]"),
    (["auger-assumptions", "--only", "hopper_50"], "--only = 'hopper_50': allowed one of ['baseline'"),
    (["auger-assumptions", "--rpm", "300"], "--rpm = '300': allowed one of ['250', '450']"),
])
def test_bad_auger_study_input_is_named_and_runs_nothing(tmp_path, args, named):
    p = study(*args, "--profile", "smoke", env={"STUDY_RESULTS": str(tmp_path)})
    assert p.returncode == 2 and named in p.stderr, p.stderr
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("args, named", [
    (["--check", "-1"], "--check = -1: allowed an integer >= 0"),
    (["--batch", "0"], "--batch = 0: allowed an integer >= 1"),
    (["--init", "8", "--budget", "5"], "--budget = 5: allowed an integer >= 8"),
])
def test_bad_calibrate_input_is_named_and_runs_nothing(tmp_path, args, named):
    p = study("calibrate", "--profile", "smoke", *args, env={"STUDY_RESULTS": str(tmp_path)})
    assert p.returncode == 2 and named in p.stderr, p.stderr
    assert not any(tmp_path.iterdir())


def test_crosscheck_refuses_a_rolling_model_liggghts_lacks(tmp_path, config_copy):
    path = config_copy(('rolling_model = "cdt"', 'rolling_model = "edem_standard"'))
    results = tmp_path / "results"
    p = study("--config", path, "crosscheck", "auger", "--profile", "smoke", env={"STUDY_RESULTS": str(results)})
    assert p.returncode == 2, p.stdout + p.stderr
    assert "numerics.rolling_model" in p.stderr and '"cdt" for a code-to-code check' in p.stderr, p.stderr
    assert not results.exists()


@pytest.mark.parametrize("value, allowed", [("5.0", "a number in [10, inf]"), ('"soon"', "a number in [10, inf]"),
                                            ("nan", "a number in [10, inf]")])
def test_a_bad_stall_timeout_is_named(config_copy, value, allowed):
    path = config_copy(("stall_timeout_s = 300.0", f"stall_timeout_s = {value}"))
    p = study("--config", path, "check-config")
    assert p.returncode == 2 and "runner.stall_timeout_s" in p.stderr and allowed in p.stderr, p.stderr


@pytest.mark.parametrize("args", [["run", "--jobs", "-1"], ["run", "--jobs", "0"], ["validate", "--jobs", "-1"],
                                  ["validate", "--jobs", "0"], ["calibrate", "--jobs", "0"],
                                  ["rig-check", "--jobs", "-2"], ["auger-assumptions", "--jobs", "0"]])
def test_jobs_below_one_is_named_and_runs_nothing(tmp_path, args):
    p = study(*args, "--profile", "smoke", env={"STUDY_RESULTS": str(tmp_path)})
    assert p.returncode == 2 and f"--jobs = {args[-1]}: allowed an integer >= 1" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and not any(tmp_path.iterdir())


def tree(folder):
    """Every path under `folder` with its size (what a refused command must leave as it was)."""
    return {str(p): p.stat().st_size for p in sorted(folder.rglob("*"))}


@pytest.mark.parametrize("args", [["run", "--jobs", "-1"], ["run", "--jobs", "0"], ["validate", "--jobs", "-1"],
                                  ["validate", "--jobs", "0"]])
def test_jobs_below_one_on_a_study_ready_for_the_step_runs_nothing(tmp_path, args):
    """The same on a study the step would work on (run: designed, no run finished; validate: analysed), so
    that nothing but --jobs stops it (on the old main run started a job, validate a traceback or 8 runs)."""
    import fakestudy
    root = tmp_path / "results" / "smoke"
    env = {"STUDY_CONFIG": str(fakestudy.config_copy(tmp_path)), "STUDY_RESULTS": str(root.parent)}
    if args[0] == "run":
        assert study("design", "--profile", "smoke", env=env).returncode == 0
    else:
        env, root = fakestudy.make(tmp_path / "analysed")
        for step in ("collect", "analyze"):
            assert study(step, "--profile", "smoke", env=env).returncode == 0, step
    before = tree(root)
    p = study(*args, "--profile", "smoke", env=env)
    assert p.returncode == 2 and f"--jobs = {args[-1]}: allowed an integer >= 1" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and tree(root) == before
