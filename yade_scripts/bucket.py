"""Bucket-discharged angle of repose (§Bucket-discharged AOR test, Fig. 2 left).

Acrylic box (length x width x height, x = 0 at the back wall, gate at
x = length), loosely filled: kernels rain in from a dilute cloud, settle
(kinetic-energy criterion) and are struck off at fill_height_mm. The gate is
lifted at gate_speed_m_s; grain leaving the box is counted and removed once
it is past the gate sill. When the flow has stopped (KE/mass < ke_stop, or
time_cap_s), the corn height is read on cell_mm cells along the length in
the middle band of the width (postproc.surface.top_surface), the angle is
fitted over the sloping part (postproc.angles.bucket_angle) and compared with
the lab profile by eq. 1 (postproc.mse.bucket_mse).

Run: ./study run-one bucket --shape 2 --profile quick --set cc_stat=0.3 --out DIR
"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[1]))

import numpy as np  # noqa: E402
from yade import O, TranslationEngine  # noqa: E402

from geometry import export, rigs  # noqa: E402
from postproc import angles, mse, surface  # noqa: E402
from studylib.config import data_path  # noqa: E402
from yade_scripts import bed, fill, scene  # noqa: E402

COLUMN_FACTOR = 3.0          # pouring column height / fill height (dilute enough for random addition)
MIN_FLOW_S = 0.2             # [s] after the gate is clear, before the flow may count as stopped

RUN = scene.Run("bucket")
p = RUN.p
RUN.setup_contacts()
L, W = p["length_mm"] * 1e-3, p["width_mm"] * 1e-3
H_fill = p["fill_height_mm"] * 1e-3
H_col = COLUMN_FACTOR * H_fill
parts = rigs.bucket(p, wall_height=H_col)
RUN.add_mesh(*parts["box"], "acrylic")
gate = RUN.add_mesh(*parts["gate"], "acrylic")


def in_box(pts, r):
    return bool(((pts[:, 0] - r > 0) & (pts[:, 0] + r < L) & (pts[:, 1] - r > 0) & (pts[:, 1] + r < W)
                 & (pts[:, 2] - r > 0) & (pts[:, 2] + r < H_col)).all())


n = fill.kernel_count(L * W * H_fill, RUN.derived["clump_volume_m3"])
kernels = bed.pour(RUN, in_box, (0, 0, 0), (L, W, H_col), n)
lift = TranslationEngine(ids=list(gate), translationAxis=(0, 0, 1), velocity=0.0, label="gate")
RUN.start(before_newton=[lift])

# ---- loose fill: settle, strike off at the fill height, settle again
fill_stop = bed.settle(RUN, kernels, p["ke_stop_j_per_kg"], p["fill_time_cap_s"], min_s=0.1)
kernels, excess = bed.split(kernels, lambda x, y, z: z <= H_fill)
bed.remove(excess)
bed.settle(RUN, kernels, p["ke_stop_j_per_kg"], p["fill_time_cap_s"])
c, r = bed.spheres(kernels)
x_edges = np.arange(0.0, L + 1e-9, p["cell_mm"] * 1e-3)
h_fill = surface.top_surface(c, r, x_edges, (0.0, W))
fill_mass = bed.total_mass(kernels)
fill_height = float(np.mean(h_fill))
fill_time = O.time
n_filled = len(kernels)

# ---- lift the gate and let the grain discharge
lift.velocity = p["gate_speed_m_s"]
discharged, t_open = 0.0, O.time
t_clear = (H_fill + 0.02) / p["gate_speed_m_s"]        # gate bottom 20 mm above the fill
gate_open = False
chunk = max(1, int(0.01 / O.dt))
stopped_by = "time_cap"
while O.time - t_open < p["time_cap_s"]:
    RUN.advance(chunk)
    RUN.check_time()
    if not gate_open and O.time - t_open > t_clear:
        for i in gate:                              # clear of the grain: drop the gate from the scene
            O.bodies.erase(i)
        RUN.walls.remove(gate)
        lift.dead, gate_open = True, True
    kernels, gone = bed.split(kernels, lambda x, y, z: x < L + 0.01 and z > -0.02)
    discharged += bed.remove(gone)
    if O.time - t_open > t_clear + MIN_FLOW_S and bed.kinetic_energy_per_kg(kernels) < p["ke_stop_j_per_kg"]:
        stopped_by = "ke"
        break

# ---- measure: height profile along the middle band, angle, eq. 1
c, r = bed.spheres(kernels)
band = p["profile_band_mm"] * 1e-3
h = surface.top_surface(c, r, x_edges, (W / 2 - band / 2, W / 2 + band / 2))
x_mm = 0.5 * (x_edges[:-1] + x_edges[1:]) * 1e3
h_mm = h * 1e3
fit = angles.bucket_angle(x_mm * 1e-3, h, L)
x_lab, h_lab = mse.lab_profile(data_path(RUN.cfg, RUN.cfg["lab"]["bucket_profile_csv"]))
_, h_ref = mse.profile_for_rig(x_lab, h_lab, RUN.cfg["rigs"]["bucket"]["length_mm"], p["length_mm"], p["cell_mm"])
np.savetxt(RUN.out / "profile.csv", np.column_stack([x_mm, h_mm, h_ref]), delimiter=",",
           header="x_mm,h_sim_mm,h_lab_mm", comments="", fmt="%.3f")
bed.snapshot(RUN.out / "particles.vtk", kernels)
for name, mesh in parts.items():
    export.write_mesh(RUN.out / f"geometry_{name}.vtk", *mesh)
RUN.finish({
    "aor_deg": fit["angle_deg"], "aor_fit_r2": fit["r2"], "aor_fit_method": fit["method"], "aor_plateau_cells": fit["plateau_cells"],
    "mse_mm2": mse.bucket_mse(h_mm, h_ref), "profile_x_mm": x_mm, "profile_h_mm": h_mm, "profile_lab_mm": h_ref,
    "fill_mass_kg": fill_mass, "fill_height_mm": fill_height * 1e3,
    "fill_bulk_density_kg_m3": fill_mass / (L * W * fill_height), "fill_stopped_by": fill_stop,
    "fill_sim_time_s": fill_time, "n_clumps_filled": n_filled, "n_clumps": len(kernels),
    "mass_in_box_kg": bed.total_mass(kernels), "mass_discharged_kg": discharged, "discharge_stopped_by": stopped_by,
    "discharge_sim_time_s": O.time - t_open})
