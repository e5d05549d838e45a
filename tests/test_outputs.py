"""Outputs that cannot mislead (issue 35, items 2-5, 8): what a later step reads is complete or not
replaced, records what it was made from, and is refused when stale; collect and design lose no
tables; results are checked for meaning. On a smoke study of made-up runs (tests/fakestudy.py: no
YADE), through ./study as a user runs it."""
import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest

import fakestudy
from conftest import ROOT, study
from core import config
from core.layout import Paths
from core.study import Study


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    """(env, results/smoke) of a made-up finished smoke study, collected and analysed."""
    env, root = fakestudy.make(tmp_path_factory.mktemp("fake"))
    for step in ("collect", "analyze"):
        p = study(step, "--profile", "smoke", env=env)
        assert p.returncode == 0, p.stdout + p.stderr
    return env, root


@pytest.fixture
def fake(analysed, tmp_path):
    """A copy of `analysed` of this test's own."""
    env, root = analysed
    shutil.copytree(root.parent, tmp_path / "results")
    return {**env, "STUDY_RESULTS": str(tmp_path / "results")}, tmp_path / "results" / "smoke"


def files(folder):
    """{name: bytes} of the files in `folder`."""
    return {p.name: p.read_bytes() for p in sorted(Path(folder).iterdir()) if p.is_file()}


def new_file(paths, old):
    """Some file of `paths` holds other bytes than `old` (and is not empty)."""
    for path in paths:
        try:
            if path.read_bytes() not in (b"", old):
                return True
        except FileNotFoundError:
            pass
    return False


def edit_result(root, run, **values):
    path = root / "runs" / run / "result.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), **values}))
    return path


def test_a_killed_analyze_leaves_the_old_analysis_and_report_refuses_it(fake):
    env, root = fake
    assert study("report", "--profile", "smoke", env=env).returncode == 0
    edit_result(root, "bucket_s1_p01", cpu_s=7200.0)               # runs.csv changes
    assert study("collect", "--profile", "smoke", env=env).returncode == 0
    before = files(root / "analysis")
    proc = subprocess.Popen([str(ROOT / "study"), "analyze", "--profile", "smoke"], cwd=ROOT, env={**os.environ, **env},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while not new_file(root.glob("analysis*/mse.csv"), before["mse.csv"]):
        assert proc.poll() is None and time.time() < deadline, "analyze ended before it wrote mse.csv"
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)                                # half-way: mse.csv new, the rest not yet
    proc.wait()
    assert files(root / "analysis") == before                       # the old analysis, whole
    p = study("report", "--profile", "smoke", env=env)
    assert p.returncode == 2 and "analysis/ was made from another runs.csv: run ./study analyze" in p.stderr
    assert study("analyze", "--profile", "smoke", env=env).returncode == 0
    assert study("report", "--profile", "smoke", env=env).returncode == 0
    assert not list(root.glob("analysis.*"))                        # the killed one's folder is gone


def test_a_crashed_analyze_leaves_the_old_analysis(fake, monkeypatch):
    env, root = fake
    from postproc import analysis, calibration
    before = files(root / "analysis")
    edit_result(root, "anchor_s2_p02", aor_deg=33.0)
    assert study("collect", "--profile", "smoke", env=env).returncode == 0
    monkeypatch.setattr(calibration, "calibrate", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        analysis.analyze(config.load(env["STUDY_CONFIG"]), root)
    assert files(root / "analysis") == before and not list(root.glob("analysis.*"))


def test_report_and_validate_refuse_an_analysis_of_another_runs_csv(fake):
    env, root = fake
    edit_result(root, "anchor_s1_p03", cpu_s=99.0)
    assert study("collect", "--profile", "smoke", env=env).returncode == 0      # collect, no analyze
    for step in ("report", "validate"):
        p = study(step, "--profile", "smoke", env=env)
        assert p.returncode == 2 and "analysis/ was made from another runs.csv: run ./study analyze" in p.stderr
    assert not (root / "report").exists() and not (root / "validation").exists()


def test_report_refuses_a_cost_csv_of_another_runs_csv(fake):
    env, root = fake
    runs = pd.read_csv(root / "runs.csv")
    runs.iloc[:-1].to_csv(root / "runs.csv", index=False)          # as a collect killed between its two files
    p = study("report", "--profile", "smoke", env=env)
    assert p.returncode == 2 and "cost.csv was made from another runs.csv: run ./study collect" in p.stderr


def test_report_refuses_a_validation_at_another_point_and_a_stale_calibration(fake):
    env, root = fake
    opt = json.loads((root / "analysis" / "optimum.json").read_text())
    (root / "validation").mkdir()
    moved = {**opt["optimum"], "cc_stat": opt["optimum"]["cc_stat"] + 0.01}
    (root / "validation" / "validation.json").write_text(json.dumps({"shape": opt["best_shape"], "optimum": moved}))
    p = study("report", "--profile", "smoke", env=env)
    assert p.returncode == 2 and "validation/ was made at another parameter point than analysis/optimum.json " \
                                 "gives: run ./study validate" in p.stderr
    (root / "validation" / "validation.json").unlink()
    (root / "calibrate").mkdir()
    (root / "calibrate" / "calibrate.json").write_text(json.dumps({"shape": 2, "made_from": {"runs.csv": "0" * 64}}))
    p = study("report", "--profile", "smoke", env=env)
    assert p.returncode == 2 and "calibrate/ was made from another runs.csv: run ./study calibrate --shape 2" in p.stderr


def test_the_report_records_its_inputs(fake):
    env, root = fake
    assert study("report", "--profile", "smoke", env=env).returncode == 0
    made_from = json.loads((root / "report" / "summary.json").read_text())["made_from"]
    from core.atomic import sha256
    assert made_from["runs.csv"] == sha256(root / "runs.csv") and made_from["analysis/optimum.json"] == \
        sha256(root / "analysis" / "optimum.json") and made_from["validation/validation.json"] is None


def test_collect_without_tables_refuses_and_keeps_runs_csv(fake):
    env, root = fake
    before = (root / "runs.csv").read_bytes()
    (root / "batch").rename(root / "batch.x")
    p = study("collect", "--profile", "smoke", env=env)
    assert p.returncode == 2 and "run ./study design first" in p.stderr and "Traceback" not in p.stderr
    assert (root / "runs.csv").read_bytes() == before


@pytest.mark.parametrize("step", ["run", "collect"])
def test_a_missing_table_is_named(fake, step):
    env, root = fake
    before = (root / "runs.csv").read_bytes()
    for table in root.glob("batch/*_s2*.table"):
        table.unlink()
    p = study(step, "--profile", "smoke", env=env)
    assert p.returncode == 2 and "batch/bucket_s2.table = 'missing'" in p.stderr and "run ./study design" in p.stderr
    assert (root / "runs.csv").read_bytes() == before


def test_an_interrupted_design_leaves_the_old_tables_and_a_whole_design_replaces_them(fake, monkeypatch, tmp_path):
    env, root = fake
    own = shutil.copytree(Path(env["STUDY_CONFIG"]).parent, tmp_path / "config")   # edited below: not the module's
    env = {**env, "STUDY_CONFIG": str(own / "study.toml")}
    from doe import design
    before = {p.name: p.read_bytes() for p in root.glob("batch/**/*.table")}
    cfg = config.load(env["STUDY_CONFIG"])
    cfg["doe"]["seed"] += 1                                          # another design
    written = []

    def write_table(path, rows, real=design.write_table):
        if len(written) == 3:
            raise KeyboardInterrupt
        written.append(path)
        return real(path, rows)
    monkeypatch.setattr(design, "write_table", write_table)
    with pytest.raises(KeyboardInterrupt):
        design.write(Study(cfg, "smoke", Paths(root)))
    assert {p.name: p.read_bytes() for p in root.glob("batch/**/*.table")} == before
    assert study("run", "--profile", "smoke", env=env).returncode == 0        # the study as it was
    path = Path(env["STUDY_CONFIG"])
    path.write_text(path.read_text().replace("shapes = [1, 2]\ndoe_points = 3", "shapes = [1]\ndoe_points = 3", 1))
    p = study("design", "--profile", "smoke", env=env)
    assert p.returncode == 0, p.stderr
    assert sorted(t.name for t in root.glob("batch/*.table")) == ["anchor_s1.table", "anchor_s1_replicates.table",
                                                                  "bucket_s1.table", "bucket_s1_replicates.table"]


@pytest.mark.parametrize("lose, named", [
    ("anchor_s2_r01.table", "calibrate/batch/bucket_s2_r01.table = 'missing': allowed 2 runs, those of rounds.csv"),
    ("check_r01", "calibrate/batch/bucket_s2_check_r01.table = 'missing'"),
    ("row", "calibrate/batch/bucket_s2_r00.table = '2 runs': allowed 3 runs"),
])
def test_collect_of_a_calibration_that_lost_a_table_refuses(tmp_path, lose, named):
    env, root = fakestudy.make_calibration(tmp_path)
    p = study("collect", "--profile", "smoke", env=env)
    assert p.returncode == 0 and len(pd.read_csv(root / "runs.csv")) == 2 * (3 + 2 + 2), p.stderr
    before = (root / "runs.csv").read_bytes()
    batch = root / "calibrate" / "batch"
    if lose == "row":
        table = batch / "bucket_s2_r00.table"
        table.write_text("".join(table.read_text().splitlines(True)[:-1]))
    else:
        for t in batch.glob(f"*{lose}*" if lose.startswith("check") else lose.replace("anchor", "*")):
            t.unlink()
    p = study("collect", "--profile", "smoke", env=env)
    assert p.returncode == 2 and named in p.stderr and "run ./study calibrate" in p.stderr, p.stderr
    assert (root / "runs.csv").read_bytes() == before


@pytest.mark.parametrize("run, values, named", [
    ("bucket_s1_p01", {"aor_deg": -45.0}, "aor_deg = -45.0: an angle in [0, 90] deg required"),
    ("bucket_s1_p02", {"aor_deg": 1e300}, "aor_deg = 1e+300: an angle in [0, 90] deg required"),
    ("anchor_s1_p01", {"aor_positions_deg": [30.0, 95.0, 30.0, 30.0]}, "aor_positions_deg[1] = 95.0: an angle"),
    ("anchor_s2_p01", {"mse_deg2": -1.0}, "mse_deg2 = -1.0: a finite number >= 0 required"),
    ("anchor_s2_p03", {"aor_positions_deg": [30.0, 31.0], "aor_fit_methods": ["flank"] * 2},
     "aor_positions_deg = [30.0, 31.0]: a list of 4 items"),
    ("bucket_s2_p01", {"mass_discharged_kg": 0.0}, "an angle only with kernels discharged"),
    ("bucket_s2_p03", {"run_id": "bucket_s2_p01"}, "run_id = 'bucket_s2_p01': must equal 'bucket_s2_p03'"),
    ("anchor_s1_c1", {"cc_stat": 0.9}, "cc_stat = 0.9: must equal"),
])
def test_results_out_of_range_or_naming_another_run_are_refused(fake, run, values, named):
    env, root = fake
    before = (root / "runs.csv").read_bytes()
    path = edit_result(root, run, **values)
    p = study("collect", "--profile", "smoke", env=env)
    assert p.returncode == 1 and str(path) in p.stderr and named in p.stderr, p.stderr
    assert (root / "runs.csv").read_bytes() == before


def test_an_anchor_side_that_fell_back_is_flagged_not_counted(fake):
    env, root = fake
    res = json.loads((root / "runs" / "anchor_s1_p02" / "result.json").read_text())
    sides = [res["aor_positions_deg"][0], 0.0, *res["aor_positions_deg"][2:]]
    edit_result(root, "anchor_s1_p02", aor_positions_deg=sides, aor_deg=sum(sides) / 4,
                aor_fit_methods=["flank", "flat", "flank", "all_cells"])
    p = study("collect", "--profile", "smoke", env=env)
    assert p.returncode == 0 and "fell back to the default angle" in p.stdout and "anchor_s1_p02" in p.stdout
    row = pd.read_csv(root / "runs.csv").set_index("run_id").loc["anchor_s1_p02"]
    measured = [sides[0], *sides[2:]]
    assert pd.isna(row.aor_pos2) and row.aor_sides_measured == 3 and row.aor_deg == pytest.approx(sum(measured) / 3)
    assert study("analyze", "--profile", "smoke", env=env).returncode == 0
    err = pd.read_csv(root / "analysis" / "mse.csv").set_index("run_id").loc["anchor_s1_p02"]
    lab = config.load(env["STUDY_CONFIG"])["lab"]["anchor_aor_deg"]
    assert err.sides == 3 and err.mse == pytest.approx(sum((a - lab) ** 2 for a in measured) / 3)


def test_replicates_that_agree_exactly_are_analysed(tmp_path):
    env, root = fakestudy.make(tmp_path, noise_deg=0.0)
    assert study("collect", "--profile", "smoke", env=env).returncode == 0
    p = study("analyze", "--profile", "smoke", env=env)
    assert p.returncode == 0, p.stderr[-2000:]
    cal = json.loads((root / "analysis" / "calibration.json").read_text())
    assert {r: n["sd"] for r, n in cal["noise"].items()}["bucket_aor_deg"] == 0.0
    assert all(s["cv_rmse_over_noise_sd"] is None for r, s in cal["surrogates"].items() if r.endswith("aor_deg"))
    assert study("report", "--profile", "smoke", env=env).returncode == 0


@pytest.mark.parametrize("step", ["check-config", "design"])
def test_a_seed_yade_cannot_take_is_refused_up_front(tmp_path, config_copy, step):
    path = config_copy(("seed = 20190101", f"seed = {2**31}"))
    p = study("--config", path, "--results", tmp_path, step, "--profile", "smoke")
    assert p.returncode == 2 and f"doe.seed = {2**31}: allowed an integer in [0, {2**31 - 1 - 50}]" in p.stderr
    assert not (tmp_path / "smoke" / "batch").exists()


def test_a_non_rpm_key_of_the_mass_flow_is_named_as_such(config_copy):
    path = config_copy(('mass_flow_kg_s = { "250" = 1.52', 'mass_flow_kg_s = { fast = 2.0, "250" = 1.52'))
    p = study("--config", path, "check-config")
    assert p.returncode == 2 and "lab.mass_flow_kg_s.fast = 2.0: allowed a key that is a speed in rpm" in p.stderr
    assert "spheres" not in p.stderr
