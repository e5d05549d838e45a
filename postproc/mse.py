"""Calibration errors against the lab (§DEM Sensitivity and Optimization Criteria).

- bucket_mse, eq. 1: mean over the N grid cells of (h_s - h_exp)^2 [mm^2].
- anchor_mse, eq. 2: mean over the N sampling positions (sides) of
  (AOR_s - AOR_exp)^2 [deg^2]; AOR_exp is the lab mean or one value per position.
- lab_profile: the lab bucket profile h_exp(x) [mm] (CSV x_mm,h_mm; '#' comments).
- profile_for_rig: the lab profile on a rig of another length. Cells are keyed
  by distance from the gate d = L - x, since the drained slope ends at the gate
  sill: a shorter rig takes the lab cells nearest the gate (linear
  interpolation on d at the rig's cell centres); a longer rig has no reference.
"""
import numpy as np


def bucket_mse(h_sim_mm, h_exp_mm):
    """Eq. 1 [mm^2] over matching cell arrays of heights [mm]."""
    h_sim, h_exp = np.asarray(h_sim_mm, float), np.asarray(h_exp_mm, float)
    if h_sim.shape != h_exp.shape:
        raise ValueError(f"profile shapes differ: simulated {h_sim.shape}, lab {h_exp.shape}")
    return float(np.mean((h_sim - h_exp) ** 2))


def anchor_mse(aor_sim_deg, aor_exp_deg):
    """Eq. 2 [deg^2]: AOR per position [deg] against a scalar or per-position lab AOR [deg]."""
    aor_sim = np.asarray(aor_sim_deg, float)
    aor_exp = np.broadcast_to(np.asarray(aor_exp_deg, float), aor_sim.shape)
    return float(np.mean((aor_sim - aor_exp) ** 2))


def lab_profile(csv_path):
    """Return (x_mm, h_mm) arrays from a CSV with header x_mm,h_mm and '#' comment lines."""
    with open(csv_path) as f:
        rows = [line for line in f if line.strip() and not line.lstrip().startswith("#")]
    if not rows or [c.strip() for c in rows[0].split(",")] != ["x_mm", "h_mm"]:
        raise ValueError(f"{csv_path}: expected the header x_mm,h_mm")
    data = np.loadtxt(rows[1:], delimiter=",", ndmin=2)
    return data[:, 0], data[:, 1]


def profile_for_rig(x_lab_mm, h_lab_mm, lab_length_mm, rig_length_mm, cell_mm):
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
