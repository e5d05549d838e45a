"""The lab data a run compares with (numpy only).

- lab_profile: the lab bucket profile h_exp(x) [mm] (CSV x_mm,h_mm; '#' comments).
- profile_for_rig: the lab profile on a rig of another length. Cells are keyed
  by distance from the gate d = L - x, since the drained slope ends at the gate
  sill: a shorter rig takes the lab cells nearest the gate (linear
  interpolation on d at the rig's cell centres); a longer rig has no reference.
- bucket_reference: that profile for a bucket rig of the config.
"""
from pathlib import Path

import numpy as np

from core.config import Config, data_path


def lab_profile(csv_path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Return (x_mm, h_mm) arrays from a CSV with header x_mm,h_mm and '#' comment lines."""
    with open(csv_path) as f:
        rows = [line for line in f if line.strip() and not line.lstrip().startswith("#")]
    if not rows or [c.strip() for c in rows[0].split(",")] != ["x_mm", "h_mm"]:
        raise ValueError(f"{csv_path}: expected the header x_mm,h_mm")
    data = np.loadtxt(rows[1:], delimiter=",", ndmin=2)
    return data[:, 0], data[:, 1]


def profile_for_rig(x_lab_mm: np.ndarray, h_lab_mm: np.ndarray, lab_length_mm: float, rig_length_mm: float,
                    cell_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (x_mm, h_mm) at the centres of the rig's cells [mm] (x from its back wall).

    Rig cells nearer the gate (or the wall) than the outermost lab cell centre
    take that lab cell's height. Raises ValueError for a rig longer than the
    lab bucket or not a whole number of cells long.
    """
    if rig_length_mm > lab_length_mm:
        raise ValueError(f"rig length {rig_length_mm} mm exceeds the lab bucket ({lab_length_mm} mm)")
    n = round(rig_length_mm / cell_mm)
    if not np.isclose(n * cell_mm, rig_length_mm):
        raise ValueError(f"rig length {rig_length_mm} mm is not a whole number of {cell_mm} mm cells")
    x = cell_mm * (np.arange(n) + 0.5)
    d_lab = lab_length_mm - np.asarray(x_lab_mm, float)
    order = np.argsort(d_lab)
    h = np.interp(rig_length_mm - x, d_lab[order], np.asarray(h_lab_mm, float)[order])
    return x, h


def bucket_reference(cfg: Config, length_mm: float, cell_mm: float) -> np.ndarray:
    """Lab heights [mm] at the cell centres of a bucket `length_mm` long with `cell_mm` cells."""
    x_lab, h_lab = lab_profile(data_path(cfg, cfg["lab"]["bucket_profile_csv"]))
    return profile_for_rig(x_lab, h_lab, cfg["rigs"]["bucket"]["length_mm"], length_mm, cell_mm)[1]
