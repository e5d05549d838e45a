"""Rig-check verdicts on synthetic run tables (postproc.rig_check)."""
import json

import numpy as np
import pandas as pd
import pytest

from postproc.rig_check import rig_check

POINTS = ("low", "table2", "high")
SPREAD = (-1.0, 0.0, 1.0)                         # three seeds around each mean: seed sd exactly 1 deg


def runs(rig, means, spread=SPREAD, **columns):
    """One row per seed and point (low, table2, high) at means [deg]; columns: {name: value per row}."""
    rows = [dict(rig=rig, point=p, seed=s, aor_deg=m + d) for p, m in zip(POINTS, means)
            for s, d in enumerate(spread)]
    table = pd.DataFrame(rows)
    for name, values in columns.items():
        table[name] = values
    return table


def verdicts(table, references=None, rig=None):
    result, _ = rig_check(table, references)
    return result["rigs"][rig or table["rig"].iloc[0]]["verdicts"]


def test_rising_rig_passes():
    table = runs("bucket", (20.0, 25.0, 30.0), plateau_cells=0, flank_too_short=False)
    result, flat = rig_check(table)
    rig = result["rigs"]["bucket"]
    assert rig["verdicts"] == {"monotone": True, "not_saturated": True, "tracks_paper": None, "pass": True}
    assert rig["pooled_sd_deg"] == pytest.approx(1.0) and rig["rise_deg"] == pytest.approx(10.0)
    assert rig["points"]["table2"] == {"n": 3, "mean_deg": 25.0, "sd_deg": 1.0, "plateau_cells": 0.0,
                                       "flank_too_short": 0.0, "paper_deg": None, "paper_n": 0}
    json.dumps(result, allow_nan=False)
    assert flat["point"].tolist() == list(POINTS) and flat["pass"].tolist() == [True] * 3


def test_falling_rig_fails():
    v = verdicts(runs("anchor", (30.0, 28.0, 25.0), saturated=False))
    assert v["monotone"] is False and v["not_saturated"] is True and v["pass"] is False


@pytest.mark.parametrize("table2, monotone", [(18.0, True), (17.9, False)])
def test_a_step_may_fall_by_at_most_two_sd(table2, monotone):
    assert verdicts(runs("bucket", (20.0, table2, 30.0)))["monotone"] is monotone


@pytest.mark.parametrize("high, monotone", [(22.0, False), (22.1, True)])
def test_rise_must_exceed_two_sd(high, monotone):
    assert verdicts(runs("bucket", (20.0, 21.0, high)))["monotone"] is monotone


def test_flat_rig_with_big_scatter_fails():
    v = verdicts(runs("anchor", (25.0, 26.0, 27.0), spread=(-5.0, 0.0, 5.0)))
    assert v["monotone"] is False and v["pass"] is False


def test_a_saturated_or_short_run_fails_not_saturated():
    flags = [False] * 9
    flags[7] = True                                           # one high-point seed
    anchor = runs("anchor", (20.0, 25.0, 30.0), saturated=flags, apex_height_mm=np.arange(9.0))
    bucket = runs("bucket", (20.0, 25.0, 30.0), flank_too_short=flags)
    result, flat = rig_check(pd.concat([anchor, bucket], ignore_index=True))
    for rig in ("anchor", "bucket"):
        v = result["rigs"][rig]["verdicts"]
        assert v["monotone"] is True and v["not_saturated"] is False and v["pass"] is False
    high = result["rigs"]["anchor"]["points"]["high"]
    assert high["saturated"] == pytest.approx(1 / 3) and high["apex_height_mm"] == pytest.approx(7.0)
    assert result["rigs"]["bucket"]["points"]["high"]["apex_height_mm"] is None
    assert len(flat) == 6 and not flat["not_saturated"].any()


@pytest.mark.parametrize("high, tracks", [(32.0, True), (38.0, True), (31.9, False), (38.1, False)])
def test_tracks_paper_within_a_factor_of_two(high, tracks):
    paper = {"anchor": {"table2": 30.0, "high": 34.0}}       # paper rise 4 deg; ours: high - 30
    v = verdicts(runs("anchor", (20.0, 30.0, high)), paper)
    assert v["tracks_paper"] is tracks and v["monotone"] is True and v["pass"] is tracks


def test_tracks_paper_needs_both_references():
    table = runs("anchor", (20.0, 30.0, 34.0))
    assert verdicts(table, {"anchor": {"table2": 30.0}})["tracks_paper"] is None
    assert verdicts(table, {"bucket": {"table2": 21.0, "high": 28.0}})["tracks_paper"] is None
    result, flat = rig_check(table, {"anchor": {"table2": 30.0, "high": 32.0}})
    assert result["rigs"]["anchor"]["rise_ratio"] == pytest.approx(2.0)
    assert flat["paper_deg"].tolist()[1:] == [30.0, 32.0] and np.isnan(flat["paper_deg"].iloc[0])


def test_unreplicated_rig_cannot_pass():
    single = runs("bucket", (20.0, 25.0, 30.0), spread=(0.0,))
    result, _ = rig_check(single)
    rig = result["rigs"]["bucket"]
    assert rig["pooled_sd_deg"] is None and rig["points"]["low"]["sd_deg"] is None
    assert rig["verdicts"]["monotone"] is None and rig["verdicts"]["pass"] is None
    assert verdicts(runs("bucket", (20.0, 25.0, 30.0), spread=(0.0,), saturated=True))["pass"] is False


def test_failed_runs_are_left_out_and_bad_tables_refused():
    table = runs("bucket", (20.0, 25.0, 30.0))
    table.loc[0, "aor_deg"] = np.nan
    assert rig_check(table)[0]["rigs"]["bucket"]["points"]["low"]["n"] == 2
    with pytest.raises(ValueError, match="unknown points"):
        rig_check(table.assign(point="mid"))
    with pytest.raises(ValueError, match="appears twice"):
        rig_check(table.assign(seed=0))
    with pytest.raises(ValueError, match="missing columns"):
        rig_check(table.drop(columns="seed"))


@pytest.mark.parametrize("paper, within", [(24.0 + 2 * 1.6, True), (24.0 - 2 * 1.8, False)])
def test_scale_bridge_weighs_the_difference_by_its_own_sd(paper, within):
    """A mean of n seeds beside one paper-size run: sd of the difference = sd sqrt(1/n + 1)."""
    table = runs("anchor", (20.0, 24.0, 36.0), spread=(-1.0, 1.0))     # per-point sd sqrt(2), n = 2
    bridge = rig_check(table, {"anchor": {"table2": paper}})[0]["rigs"]["anchor"]["bridge"]
    assert list(bridge) == ["table2"]
    b = bridge["table2"]
    assert b["diff_sd_deg"] == pytest.approx(np.sqrt(2.0) * np.sqrt(1.5))           # 1.732 deg
    assert b["diff_deg"] == pytest.approx(24.0 - paper) and b["within"] is within
    assert rig_check(runs("anchor", (20.0, 24.0, 36.0), spread=(0.0,)), {"anchor": {"table2": 24.0}}
                     )[0]["rigs"]["anchor"]["bridge"]["table2"]["within"] is None     # one seed: no sd


@pytest.mark.parametrize("offset, within", [(0.0, True), (8.0, False)])
def test_design_bridge_predicts_the_reduced_rig_at_the_reference_parameters(offset, within):
    """The design's angle surrogate at a reference run's parameters, beside the paper-size angle."""
    from postproc import calibration, surrogates
    bounds = {"cc_stat": (0.1, 0.55), "cc_roll": (0.0, 0.1), "ca_stat": (0.1, 0.55), "ca_roll": (0.0, 0.1)}
    rng = np.random.default_rng(0)
    X = pd.DataFrame(rng.uniform(*np.array(list(bounds.values())).T, (30, 4)), columns=list(bounds))
    def truth(x):
        return 10 + 40 * x["cc_stat"] + 100 * x["cc_roll"]
    model = surrogates.fit("stepwise", X, truth(X) + rng.normal(0, 1.0, 30), bounds)
    table2 = {"cc_stat": 0.169, "cc_roll": 0.0045, "ca_stat": 0.145, "ca_roll": 0.1}
    ref = {"rig": "anchor", "point": "table2", "factors": table2, "aor_deg": truth(table2) + offset}
    (row,) = calibration.predicted_bridge({"anchor_aor_deg": model}, {"anchor_aor_deg": 1.0}, [ref])
    assert row["predicted_deg"] == pytest.approx(truth(table2), abs=1.0)
    assert 1.0 < row["diff_sd_deg"] < 1.5 and row["within"] is within


def test_tracks_paper_does_not_judge_a_paper_rise_within_its_noise():
    """Seed sd 1 deg: a paper rise of 2 deg (2 sd of a one-run-per-point rise = 2.83 deg) is not
    resolved, so a reduced rise 10x larger is neither tracking nor failing; a 4 deg one is judged."""
    table = runs("anchor", (20.0, 30.0, 50.0))
    rig = rig_check(table, {"anchor": {"table2": 30.0, "high": 32.0}})[0]["rigs"]["anchor"]
    assert rig["rise_ratio"] == pytest.approx(10.0) and rig["verdicts"]["tracks_paper"] is None
    assert rig["paper_rise_sd_deg"] == pytest.approx(np.sqrt(2.0)) and "not resolved" in rig["tracks_paper_reason"]
    assert rig["verdicts"]["pass"] is True
    assert verdicts(table, {"anchor": {"table2": 30.0, "high": 34.0}})["tracks_paper"] is False   # ratio 5


def test_more_paper_seeds_resolve_the_rise_and_tighten_the_bridge():
    """Paper angles as lists (one per paper-size seed): their mean is compared, and the sds shrink
    as sqrt(1/n + 1/m) (seed sd 1 deg, n = 3 reduced seeds)."""
    table = runs("anchor", (20.0, 30.0, 34.0))
    one = rig_check(table, {"anchor": {"table2": 30.0, "high": 32.5}})[0]["rigs"]["anchor"]
    four = rig_check(table, {"anchor": {"table2": [29.0, 31.0, 30.5, 29.5], "high": [32.0, 33.0, 32.5, 32.5]}}
                     )[0]["rigs"]["anchor"]
    assert one["verdicts"]["tracks_paper"] is None                                  # 2.5 <= 2 sqrt(2)
    assert four["points"]["table2"]["paper_deg"] == pytest.approx(30.0) and four["points"]["high"]["paper_n"] == 4
    assert four["paper_rise_sd_deg"] == pytest.approx(np.sqrt(0.5))
    assert four["verdicts"]["tracks_paper"] is True and four["rise_ratio"] == pytest.approx(4.0 / 2.5)
    assert four["bridge"]["high"]["diff_sd_deg"] == pytest.approx(np.sqrt(1 / 3 + 1 / 4))


def test_reference_runs_read_every_seed_of_a_point(tmp_path, monkeypatch):
    from core import config, reference
    from core.params import material_hash
    from postproc import rig_check as rc
    cfg = config.load()
    cfg["study"]["reference_dir"] = str(tmp_path)
    params = {"cc_stat": 0.55, "cc_roll": 0.1, "ca_stat": 0.55, "ca_roll": 0.1}
    for name, seed, angle in (("anchor_high_s2", 1, 34.5), ("anchor_high_s2_seed2", 2, 36.5),
                              ("anchor_high_s5", 1, 99.0), ("anchor_table2_s2_seed3", 3, 30.0)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "params.json").write_text(json.dumps({"params": {**params, "seed": seed}}))
        (tmp_path / name / "result.json").write_text(json.dumps({"aor_deg": angle}))
        reference.record(tmp_path / name, material_hash(cfg))
    assert rc.references(cfg, 2) == {"anchor": {"table2": [30.0], "high": [34.5, 36.5]}}
    runs = rc.reference_runs(cfg, 2)
    assert [r["seed"] for r in runs] == [3, 1, 2] and runs[0]["factors"] == params
