"""The auger assumptions study (doe.auger_assumptions): one change per variant, the table."""
import numpy as np
import pytest

from core import config
from core.schema import ConfigError
from doe import auger_assumptions as aa
from measure import massflow


@pytest.fixture(scope="module")
def cfg():
    return config.load()


def test_each_variant_changes_one_assumption_from_the_baseline(cfg):
    docs = aa.docs(cfg, "quick")
    assert set(docs) == {f"{v}_{rpm}" for v in aa.variants(cfg) for rpm in ("250", "450")}
    base = docs["baseline_250"]["params"]
    assert base["length_mm"] == 327.0 and base["keep_pile"] == "no"       # the full-size auger, mass flow only
    changed = {v: {k for k, x in docs[f"{v}_250"]["params"].items() if x != base[k]} for v in aa.variants(cfg)}
    assert changed["baseline"] == set()                                   # the config itself
    assert changed["hopper_100"] == {"hopper_height_mm"}
    assert changed["clearance_2mm"] == {"flight_diameter_mm"}
    assert changed["feed_5"] == {"feed_rate_kg_s"}
    steel = docs["steel_x1.58_250"]["params"]
    assert steel["cs_stat"] == pytest.approx(1.58 * cfg["pairs"]["corn-acrylic"]["static"])
    assert docs["baseline_450"]["params"]["rpm"] == 450.0


def test_table_fits_every_runs_series_in_two_more_windows(cfg):
    """The fit window: a series whose rate steps from 1.0 to 1.2 kg/s at 1 s; the shorter-window rule
    holds first on windows that straddle the step, the last-window line reads 1.2."""
    t = np.arange(0, 2.01, 0.25)
    rate = np.where(t < 1.0, 1.0, 1.2)
    m = np.concatenate([[0.0], np.cumsum(rate[1:] * 0.25)])
    result = {"mass_flow_kg_s": 1.15, "mass_flow_r2": 1.0, "fit_method": "steady", "cpu_s": 3600.0,
              "mass_series": np.column_stack([t, m]).tolist()}
    rows = aa.table(cfg, "quick", {"baseline_250": result, "feed_5_250": {**result, "mass_flow_kg_s": 0.6}})
    by = {r["variant"]: r for r in rows}
    assert set(by) == {"baseline", "feed_5"}
    assert by["feed_5"]["rel_err_pct"] == pytest.approx(100 * (0.6 - 1.52) / 1.52)
    rule, last = (by["baseline"][k] for k in massflow.REFIT_KEYS)
    assert last == pytest.approx(1.2)
    assert 1.0 < rule < 1.2          # the 0.25 s windows agree at 1.0 s: its fit spans the step


def test_the_shorter_window_rule_is_blank_when_it_never_holds():
    t = np.arange(0, 1.51, 0.25)
    rising = 0.5 * t ** 3                                         # accelerating: no two windows agree
    rule, last = (massflow.refits(np.column_stack([t, rising]).tolist(), 0.05)[k] for k in massflow.REFIT_KEYS)
    assert rule is None and last > 0


def test_a_subset_runs_only_the_named_variants_and_speeds(cfg):
    docs = aa.docs(cfg, "quick", only=["hopper_100", "baseline"], rpms=["450"])
    assert set(docs) == {"hopper_100_450", "baseline_450"}
    assert docs["hopper_100_450"] == aa.docs(cfg, "quick")["hopper_100_450"]    # the same run as in the full study


@pytest.mark.parametrize("only, rpms, named", [(["hopper_50"], None, "--only = 'hopper_50'"),
                                               (None, ["300"], "--rpm = '300'")])
def test_an_unknown_variant_or_speed_is_named_with_the_allowed_ones(cfg, only, rpms, named):
    with pytest.raises(ConfigError, match=named) as e:
        aa.docs(cfg, "quick", only=only, rpms=rpms)
    assert "allowed one of" in str(e.value)
