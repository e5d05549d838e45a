"""The crosscheck study (bench.crosscheck_runs): run documents, comparison verdicts (no DEM run)."""
import pytest

from bench import crosscheck_runs as cr
from core import config


@pytest.fixture(scope="module")
def docs():
    return cr.docs(config.load(), "smoke", 2, [250.0, 450.0], [1, 2], {"time_cap_s": 0.5})


def result(flow, cpu=60.0):
    return {"mass_flow_kg_s": flow, "mass_flow_r2": 0.99, "n_clumps_max": 500, "volumetric_efficiency": 0.6,
            "cpu_s": cpu}


def test_docs_are_the_auger_in_mass_flow_mode_at_each_speed_and_seed(docs):
    assert set(docs) == {"250_seed1", "250_seed2", "450_seed1", "450_seed2"}
    p = docs["450_seed2"]["params"]
    assert (p["rpm"], p["seed"], p["keep_pile"], p["time_cap_s"]) == (450.0, 2, "no", 0.5)
    assert docs["250_seed1"]["physics_hash"] != docs["250_seed2"]["physics_hash"]


def test_codes_apart_beyond_their_scatter_differ_and_within_it_agree(docs):
    yade = {"250_seed1": result(1.00), "250_seed2": result(1.02), "450_seed1": result(1.50), "450_seed2": result(1.56)}
    lig = {"250_seed1": result(1.20), "250_seed2": result(1.22), "450_seed1": result(1.53), "450_seed2": result(1.50)}
    out = cr.compare(docs, yade, lig)
    assert out["250"]["verdict"].startswith("differ") and out["450"]["verdict"].startswith("agree")
    assert out["250"]["flow_difference_pct"] == pytest.approx(100 * (1.21 - 1.01) / 1.01)
    assert out["250"]["mass_flow_kg_s"]["yade_sd"] == pytest.approx(0.0141421, rel=1e-4)
    assert len(cr.lines(out)) == 2 and "+19.8 %" in cr.lines(out)[0]


def test_one_seed_or_one_code_gives_no_verdict(docs):
    one = {k: v for k, v in docs.items() if k.endswith("seed1")}
    out = cr.compare(one, {"250_seed1": result(1.0), "450_seed1": result(1.5)},
                     {"250_seed1": result(1.3), "450_seed1": None})
    assert out["250"]["verdict"].startswith("one seed") and out["450"]["verdict"].startswith("one code")
    assert out["450"]["flow_difference_pct"] is None
