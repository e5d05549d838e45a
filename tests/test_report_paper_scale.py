"""The report's "At the paper's scale" from a campaign's calibrate.json (doe.calibrate_mf.summary of
synthetic two-fidelity rounds): set, set check with its interval, Table 2 against the set, the
full-size seed noise pooled from the seeds of one point, cost."""
from types import SimpleNamespace

import numpy as np
import pandas as pd

from core import config, jsonio, reference
from core.params import material_hash
from core.names import FACTORS
from core.problem import CalibrationProblem
from doe import calibrate_mf
from postproc import report_paper_scale
from test_multifidelity import TABLE2, two_fidelity
from test_sequential import SEED_SD

BUCKET, ANCHOR = [20.0, 21.0, 22.0], [30.0, 33.0, 36.0]   # three full-size seeds at Table 2: sd 1 and 3 deg


def high_table():
    rows = [{"rig": rig, "name": f"{rig}_table2_s2_seed{k}", "seed": k, "profile": "paper", "shape": 2, **TABLE2,
             "aor_deg": a, "cpu_s": 3600.0, "physics": "current"}
            for rig, angles in (("bucket", BUCKET), ("anchor", ANCHOR)) for k, a in enumerate(angles, 1)]
    return pd.DataFrame(rows)


def test_paper_scale_reads_the_committed_campaign(tmp_path):
    cfg = config.load()
    records = two_fidelity(2)
    low = pd.DataFrame({"cpu_s": [360.0] * 10})
    doc = calibrate_mf.summary(cfg, "paper", "quick", 2, records, CalibrationProblem.of(cfg, SEED_SD), SEED_SD,
                               high_table(), low, 14, 25.0)
    cfg["study"]["reference_dir"] = str(tmp_path)
    path = report_paper_scale.campaign_file(cfg)
    path.parent.mkdir(parents=True)
    jsonio.write_json(path, doc)
    reference.record(path.parent, material_hash(cfg))
    out = report_paper_scale.summary(cfg)
    last = records[-1]
    assert out["points"] == last["points"] and out["set_check"]["matched"] == last["check"]["matched"]
    assert {f: out["set"][f]["lo"] for f in FACTORS} == last["set"]["lo"]
    assert out["seed_noise"]["sd"] == {"bucket_aor_deg": 1.0, "anchor_aor_deg": 3.0}
    assert out["seed_noise"]["dof"] == {"bucket_aor_deg": 2, "anchor_aor_deg": 2}
    assert out["cost_core_h"]["high"] == 6.0 and out["cost_core_h"]["low"] == 1.0
    assert out["table2"]["point"] == TABLE2 and isinstance(out["table2"]["in_set"], bool)
    html = report_paper_scale.section(SimpleNamespace(cfg=cfg))
    assert f"{last['check']['matched']} of {last['check']['checked']} points" in html
    assert ("inside" if out["table2"]["in_set"] else "outside") + " the full-size set" in html
    assert np.isfinite(out["cost_core_h"]["lhs_estimate"]) and out["cost_core_h"]["lhs_estimate"] > 0
    widest = max(FACTORS, key=lambda f: last["set"]["frac"][f])        # ./study validate-set's points
    assert set(doc["validation_points"]) == {"table2", f"lo_{widest}", f"hi_{widest}", "nearest"}
    assert doc["validation_points"][f"lo_{widest}"][widest] == last["kept"][widest].min()
    assert out["validation"] is None                                   # before ./study validate-set


def test_no_campaign_is_a_missing_part(tmp_path):
    cfg = config.load()
    cfg["study"]["reference_dir"] = str(tmp_path)
    assert report_paper_scale.summary(cfg) is None
    from postproc.report_data import Missing, attempt
    assert isinstance(attempt(report_paper_scale.section, SimpleNamespace(cfg=cfg)), Missing)
