"""The auger assumptions study (doe.auger_assumptions): one change per variant, the table."""
import numpy as np
import pytest

from core import config
from core.schema import ConfigError
from doe import auger_assumptions as aa


@pytest.fixture(scope="module")
def cfg():
    return config.load()


def test_each_variant_changes_one_assumption_from_the_baseline(cfg):
    docs = aa.docs(cfg, "quick")
    assert set(docs) == {f"{v}_{rpm}" for v in aa.variants(cfg) for rpm in ("250", "450")}
    base = docs["baseline_250"]["params"]
    assert base["length_mm"] == 327.0 and base["keep_pile"] == "no"       # the full-size auger, mass flow only
    changed = {v: {k for k, x in docs[f"{v}_250"]["params"].items() if x != base[k]} for v in aa.variants(cfg)}
    assert changed["hopper_100"] == {"hopper_height_mm", "steady_tol"}    # baseline alone runs to its cap
    assert changed["clearance_2mm"] == {"flight_diameter_mm", "steady_tol"}
    assert changed["feed_5"] == {"feed_rate_kg_s", "steady_tol"}
    steel = docs["steel_x1.58_250"]["params"]
    assert steel["cs_stat"] == pytest.approx(1.58 * cfg["pairs"]["corn-acrylic"]["static"])
    assert docs["baseline_450"]["params"]["rpm"] == 450.0


def test_table_refits_the_baseline_with_each_window(cfg):
    t = np.arange(0, 3.01, 0.25)
    m = np.where(t < 0.5, 0.0, 1.2 * (t - 0.5))
    result = {"mass_flow_kg_s": 1.2, "mass_flow_r2": 1.0, "fit_method": "steady", "cpu_s": 3600.0,
              "mass_series": np.column_stack([t, m]).tolist()}
    rows = aa.table(cfg, "quick", {"baseline_250": result, "feed_5_250": {**result, "mass_flow_kg_s": 0.6}})
    by = {r["variant"]: r for r in rows}
    assert set(by) == {"baseline", "feed_5"} | {f"fit_window_{w:g}s" for w in aa.FIT_WINDOWS_S}
    assert by["feed_5"]["rel_err_pct"] == pytest.approx(100 * (0.6 - 1.52) / 1.52)
    assert all(by[f"fit_window_{w:g}s"]["mass_flow_kg_s"] == pytest.approx(1.2) for w in aa.FIT_WINDOWS_S)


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
