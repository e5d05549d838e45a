"""The default run's budget on any machine: each invocation times the reference run, the report scales its wall
time by it (postproc.budget)."""
import json

import pytest

from conftest import study
from postproc import budget

LIMIT = {"wall_h": 2.5, "stretch_wall_h": 2.0, "reference_cpu_s": 130.0, "reference_profile": "quick"}
SMOKE_BUDGET = ('[profiles.smoke]\n', '[profiles.smoke]\nbudget = { wall_h = 0.5, stretch_wall_h = 0.25, '
                'reference_cpu_s = 10.0, reference_profile = "smoke", source = "test" }\n')


def test_each_invocation_is_scaled_by_its_own_reference_run():
    lines = ["a 1000 start", "a 1100 reference-run cpu_s=260.0", "a 4600 calibrate",
             "b 9000 start", "b 9050 reference-run cpu_s=130.0", "b 10800 kept x"]
    refs = budget.reference_cpu(lines)
    assert refs == {"a": 260.0, "b": 130.0}
    out = budget.at_reference(budget.spans_of(lines), refs, LIMIT)
    assert out["wall_s_at_reference"] == pytest.approx(3600 * 130 / 260 + 1800)    # a ran on a machine 2x slower
    assert out["within"] and out["within_stretch"] and out["untimed"] == []
    slow = budget.at_reference({"a": 3.0 * 3600}, {"a": 130.0}, LIMIT)
    assert slow["within"] is False and slow["within_stretch"] is False


def test_an_invocation_without_its_reference_run_leaves_the_budget_unchecked():
    lines = ["a 1000 start", "a 1100 reference-run cpu_s=260.0", "a 2000 calibrate", "b 3000 start", "b 4000 calibrate"]
    out = budget.at_reference(budget.spans_of(lines), budget.reference_cpu(lines), LIMIT)
    assert out["untimed"] == ["b"] and out["wall_s_at_reference"] is None and out["within"] is None


def test_reference_run_times_the_run_and_logs_it_under_the_invocation(tmp_path, config_copy):
    cfg = config_copy(SMOKE_BUDGET)
    chain = study("--config", cfg, "check-config", "--profile", "smoke", "--chain")
    assert chain.stdout.split()[0] == "reference-run", chain.stdout
    logs = tmp_path / "results" / "smoke" / "logs"
    logs.mkdir(parents=True)
    (logs / "wall.log").write_text("inv1 1000 start\n")
    p = study("--config", cfg, "--results", tmp_path / "results", "reference-run", "--profile", "smoke")
    assert p.returncode == 0, p.stdout + p.stderr
    result = json.loads((tmp_path / "results" / "smoke" / "reference_run" / "result.json").read_text())
    assert result["shape"] == 2 and result["aor_deg"] > 0
    lines = (logs / "wall.log").read_text().splitlines()
    assert budget.reference_cpu(lines) == {"inv1": pytest.approx(result["cpu_s"], abs=0.05)}
    assert "x the budget's reference" in p.stdout


def test_a_profile_without_a_budget_times_nothing(tmp_path):
    p = study("--results", tmp_path, "reference-run", "--profile", "smoke")
    assert p.returncode == 0 and "nothing timed" in p.stdout
    assert not (tmp_path / "smoke" / "reference_run").exists()
    assert "reference-run" not in study("check-config", "--profile", "smoke", "--chain").stdout


def test_a_bad_budget_is_named(config_copy):
    cfg = config_copy(('reference_profile = "quick"', 'reference_profile = "huge"'))
    p = study("--config", cfg, "check-config")
    assert p.returncode == 2 and "reference_profile" in p.stderr and "quick" in p.stderr
