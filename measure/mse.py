"""Calibration errors against the lab (§DEM Sensitivity and Optimization Criteria).

- bucket_mse, eq. 1: mean over the N grid cells of (h_s - h_exp)^2 [mm^2].
- anchor_mse, eq. 2: mean over the N sampling positions (sides) of
  (AOR_s - AOR_exp)^2 [deg^2]; AOR_exp is the lab mean or one value per position.
The lab profile they compare with: core.lab.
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
