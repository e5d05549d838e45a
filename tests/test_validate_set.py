"""The full-size auger across the two-fidelity set (doe.validate_set, postproc.validation_set, the report's
"At the paper's scale"): which points run, what they run with, the band against the lab, and the figure.
No YADE: the auger results are a committed full-size auger's result.json with its mass flow replaced."""
import json
from types import SimpleNamespace

import pandas as pd
import pytest

from conftest import ROOT, study
from core import config, jsonio, layout, reference
from core.names import FACTORS
from core.params import child_input, material_hash
from core.problem import CalibrationProblem
from doe import validate_set
from postproc import figures, report_paper_scale, validation_set
from test_sequential import SEED_SD

TEMPLATE = ROOT / "reference/crosscheck/quick_s2/yade_450_seed2/result.json"   # a full-size auger's result
FLOWS = {"250": {"table2": 1.30, "lo_cc_roll": 1.40, "hi_cc_roll": 1.60, "nearest": 1.50},   # lab 1.52: inside
         "450": {"table2": 2.30, "lo_cc_roll": 2.00, "hi_cc_roll": 2.20, "nearest": 2.10}}   # lab 2.38: 0.18 above


def kept_sample():
    """A set's sample in which cc_roll spreads widest; its ends are rows 1 (lo) and 3 (hi)."""
    return pd.DataFrame({"cc_stat": [0.30, 0.32, 0.31, 0.29], "cc_roll": [0.020, 0.005, 0.030, 0.045],
                         "ca_stat": [0.13, 0.14, 0.12, 0.13], "ca_roll": [0.010, 0.012, 0.011, 0.009]})


def set_size():
    return {"frac": {"cc_stat": 0.1, "cc_roll": 0.8, "ca_stat": 0.2, "ca_roll": 0.05}}


def test_points_are_table2_the_ends_of_the_least_identified_factor_and_the_nearest_check_point():
    cfg = config.load()
    problem = CalibrationProblem.of(cfg, SEED_SD)
    (lab_b, _), (lab_a, _) = problem.targets["bucket_aor_deg"], problem.targets["anchor_aor_deg"]
    checked = [{**kept_sample().iloc[0].to_dict(), "bucket_aor_deg": lab_b + 3.0, "anchor_aor_deg": lab_a},
               {**kept_sample().iloc[2].to_dict(), "bucket_aor_deg": lab_b + 0.5, "anchor_aor_deg": lab_a - 1.0}]
    table2 = cfg["paper_dem"]["optimum"]
    points = validate_set.choose(kept_sample(), set_size(), checked, problem, table2)
    assert list(points) == ["table2", "lo_cc_roll", "hi_cc_roll", "nearest"]
    assert points["table2"] == {f: float(table2[f]) for f in FACTORS}
    assert points["lo_cc_roll"]["cc_roll"] == 0.005 and points["hi_cc_roll"]["cc_roll"] == 0.045
    assert points["nearest"] == {f: kept_sample().iloc[2][f] for f in FACTORS}      # nearer both targets
    assert validate_set.choose(kept_sample().iloc[:0], set_size(), [], problem, table2) == {"table2": points["table2"]}
    fallback = validate_set.choose(kept_sample(), set_size(), [], problem, table2)["nearest"]
    assert fallback in [kept_sample().iloc[i].to_dict() for i in range(4)]


def test_every_point_runs_the_full_size_auger_at_both_speeds_for_mass_flow_only():
    cfg = config.load()
    points = {"table2": dict(cfg["paper_dem"]["optimum"]), "nearest": kept_sample().iloc[2].to_dict()}
    specs = validate_set.specs(cfg, "paper", 2, points, None)
    assert sorted(specs) == ["auger_nearest_250", "auger_nearest_450", "auger_table2_250", "auger_table2_450"]
    rig, explicit = specs["auger_nearest_450"]
    assert rig == "auger" and explicit["keep_pile"] == "no" and explicit["rpm"] == 450.0
    assert explicit["cc_roll"] == points["nearest"]["cc_roll"]
    assert explicit["cs_stat"] == pytest.approx(points["nearest"]["ca_stat"] * cfg["steel_from_acrylic"]["smooth_steel_static"])
    doc = child_input(cfg, "auger", explicit, "auger_nearest_450")         # the runs' params are valid
    assert doc["params"]["keep_pile"] == "no" and doc["scale"] == {}       # full size: nothing scaled


def write_runs(base):
    template = json.loads(TEMPLATE.read_text())
    for rpm, flows in FLOWS.items():
        for tag, flow in flows.items():
            run = base / validation_set.run_name(tag, rpm)
            run.mkdir(parents=True)
            (run / "result.json").write_text(json.dumps({**template, "rpm": float(rpm), "mass_flow_kg_s": flow}))


def test_band_over_the_set_with_table2_apart_against_the_lab(tmp_path):
    cfg = config.load()
    write_runs(tmp_path)
    points = {tag: {} for tag in FLOWS["250"]}
    doc = validation_set.summarise(cfg, tmp_path, 2, points, validate_set.RULE)
    slow, fast = doc["speeds"]["250"], doc["speeds"]["450"]
    assert slow["band"]["min"] == 1.40 and slow["band"]["max"] == 1.60 and slow["band"]["n"] == 3
    assert slow["band"]["mean"] == pytest.approx(1.50) and slow["band"]["sd"] == pytest.approx(0.10)
    assert slow["table2_kg_s"] == 1.30 and slow["lab_inside"] and slow["lab_distance_kg_s"] == 0.0
    assert not fast["lab_inside"] and fast["lab_distance_kg_s"] == pytest.approx(cfg["lab"]["mass_flow_kg_s"]["450"] - 2.20)
    assert fast["liggghts"]["n"] >= 1 and slow["liggghts"] is None           # twins are committed at 450 rpm only
    text = validation_set.sentence(doc)
    assert "inside our band" in text and "kg/s outside our band" in text
    png = figures.mass_flow_band(doc, tmp_path / "band.png")
    assert png.stat().st_size > 1000


def test_the_report_shows_the_committed_validation(tmp_path):
    cfg = config.load()
    cfg["study"]["reference_dir"] = str(tmp_path)
    campaign = report_paper_scale.campaign_file(cfg).parent
    write_runs(tmp_path / "runs")
    doc = validation_set.summarise(cfg, tmp_path / "runs", 2, {tag: {} for tag in FLOWS["250"]}, validate_set.RULE)
    assert report_paper_scale.validation(cfg) is None
    assert "has not run across this set" in report_paper_scale.validation_html(None)
    campaign.mkdir(parents=True)
    jsonio.write_json(campaign / layout.VALIDATION_SET_JSON, doc)
    reference.record(campaign, material_hash(cfg))
    assert report_paper_scale.validation(cfg) == json.loads((campaign / layout.VALIDATION_SET_JSON).read_text())
    html = report_paper_scale.validation_html(report_paper_scale.validation(cfg))
    assert "1.400-1.600" in html and "no (0.180 kg/s)" in html
    from postproc.report_figures import _fig_flow_band
    assert _fig_flow_band(SimpleNamespace(cfg=cfg), tmp_path / "fig.png").is_file()


def test_validate_set_without_a_finished_campaign_names_the_folder(tmp_path):
    p = study("--results", tmp_path, "validate-set", "--profile", "paper", "--campaign", tmp_path / "none")
    assert p.returncode == 2 and "--campaign" in p.stderr and "validation_points" in p.stderr, p.stderr
    assert not (tmp_path / "paper" / "calibrate_mf" / "validation").exists()
