"""Cost estimate: the paper-size reference runs say how far it is off, and scale it."""
import json

import pytest

from core import config, reference
from core.params import material_hash
from doe import cost


@pytest.fixture()
def cfg():
    return config.load()


def write_reference(cfg, folder, profile, cpu_s):
    folder.mkdir(parents=True)
    (folder / "params.json").write_text(json.dumps({"explicit": {"profile": profile, "shape": 2}}))
    (folder / "result.json").write_text(json.dumps({"cpu_s": cpu_s}))
    reference.record(folder, material_hash(cfg))


def test_reference_runs_give_measured_over_estimated(cfg, tmp_path):
    cfg["study"]["reference_dir"] = str(tmp_path)
    assert cost.reference_ratios(cfg, 2) == {}
    est = {t: cost.run_core_hours(cfg, "paper", t, 2) * 3600.0 for t in ("bucket", "anchor")}
    write_reference(cfg, tmp_path / "bucket_table2_s2", "paper", 2.0 * est["bucket"])
    write_reference(cfg, tmp_path / "bucket_high_s2", "paper", 3.0 * est["bucket"])
    write_reference(cfg, tmp_path / "anchor_table2_s2", "paper", 1.5 * est["anchor"])
    write_reference(cfg, tmp_path / "anchor_table2_s5", "paper", 99.0 * est["anchor"])   # another shape: not read
    ratios = cost.reference_ratios(cfg, 2)
    assert ratios == pytest.approx({"bucket": 2.5, "anchor": 1.5})
    lhs, seq = cost.calibration_core_hours(cfg, "paper", 2)
    lhs2, seq2 = cost.calibration_core_hours(cfg, "paper", 2, scale=ratios)
    per_point = {t: cost.run_core_hours(cfg, "paper", t, 2) for t in ratios}
    assert lhs2 - lhs == pytest.approx(27 * (1.5 * per_point["bucket"] + 0.5 * per_point["anchor"]))
    assert seq2 / seq == pytest.approx(lhs2 / lhs)
