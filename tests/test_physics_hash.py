"""The physics hash of a run covers what changes its simulation and nothing else, so editing
a report-only value or a comment never makes finished runs stale."""
import copy

import pytest

from core import config
from core.params import child_input

CFG = config.load()

# (section, table, key): edited, the bucket run of `quick` must become stale ...
IN = [("rigs", "bucket", "gate_speed_m_s"), ("pairs", "corn-corn", "restitution"), ("pairs", "corn-acrylic", "static"),
      ("pairs", "corn-steel_plate", "rolling"), ("materials", "corn", "shear_modulus_pa"),
      ("materials", "acrylic", "poisson"), ("numerics", None, "rolling_stiffness_factor"),
      ("numerics", None, "gravity_m_s2"), ("numerics", None, "dt_rayleigh_fraction"),
      ("materials", "corn", "density_kg_m3")]
# ... and these must not
OUT = [("pairs", "corn-corn", "restitution_measured"), ("pairs", "corn-corn", "source"),
       ("materials", "corn", "source"), ("rigs", "bucket", "source"), ("numerics", None, "source"),
       ("rigs", "auger", "plate_size_mm"), ("rigs", "anchor", "fill_height_mm"), ("lab", None, "bucket_aor_deg"),
       ("lab", None, "anchor_aor_deg"), ("paper_dem", None, "bucket_aor_deg"), ("analysis", None, "n_random"),
       ("runner", None, "run_timeout_s"), ("kernel", None, "loose_fill_bulk_density_kg_m3")]


def bucket_hash(cfg):
    return child_input(cfg, "bucket", {"profile": "quick", "shape": 2}, "t")["physics_hash"]


def edited(section, table, key):
    cfg = copy.deepcopy(CFG)
    holder = cfg[section] if table is None else cfg[section][table]
    v = holder[key]
    holder[key] = v + " (edited)" if isinstance(v, str) else v * 0.8 + 0.013
    return cfg


@pytest.mark.parametrize("where", IN, ids=lambda w: ".".join(filter(None, w)))
def test_simulation_values_are_in_the_hash(where):
    assert bucket_hash(edited(*where)) != bucket_hash(CFG)


@pytest.mark.parametrize("where", OUT, ids=lambda w: ".".join(filter(None, w)))
def test_report_only_values_and_comments_are_out(where):
    assert bucket_hash(edited(*where)) == bucket_hash(CFG)


def test_clump_template_of_the_runs_shape_is_in_others_out():
    cfg = copy.deepcopy(CFG)
    cfg["clumps"]["13"]["spheres_mm"][0][3] += 0.1
    assert bucket_hash(cfg) == bucket_hash(CFG)
    cfg["clumps"]["2"]["spheres_mm"][0][3] += 0.1
    assert bucket_hash(cfg) != bucket_hash(CFG)


def test_rolling_model_is_in_the_hash_and_its_default_keeps_earlier_runs_current():
    """cdt (the default) is left out of the set-up, so runs made before the key existed keep their
    hash; edem_standard changes the simulation and so the hash."""
    doc = child_input(CFG, "bucket", {"profile": "quick", "shape": 2}, "t")
    assert "rolling_model" not in doc["setup"]["numerics"]
    cfg = copy.deepcopy(CFG)
    cfg["numerics"]["rolling_model"] = "edem_standard"
    assert child_input(cfg, "bucket", {"profile": "quick", "shape": 2}, "t")["setup"]["numerics"]["rolling_model"] == "edem_standard"
    assert bucket_hash(cfg) != bucket_hash(CFG)
