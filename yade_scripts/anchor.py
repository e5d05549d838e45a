"""Anchor-lifted angle of repose (§Anchor-lifted AOR test, Fig. 2 right).

Acrylic cylinder loosely filled around and over the anchor (square plate
with a low wall around its edge and a central tube) the same way as the
bucket. The anchor is lifted at lift_speed_m_s until its plate is
lift_clearance_mm above the fill; the grain held on it forms a heap. The rest
of the bed can no longer touch the heap and is removed, the heap settles
(KE/mass < ke_stop, or time_cap_s), and its angle is read at the 4 sides
(+x, +y, -x, -y) from side-view silhouettes between the tube and the plate
edge (postproc.angles.heap_angles), the images the lab measured from.
eq. 2 against the lab mean (postproc.mse.anchor_mse).

Run: ./study run-one anchor --shape 2 --profile quick --out DIR
"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[1]))

import numpy as np  # noqa: E402
from yade import O, TranslationEngine  # noqa: E402

from geometry import export, rigs  # noqa: E402
from postproc import angles, mse, surface  # noqa: E402
from yade_scripts import bed, fill, scene  # noqa: E402

FILL_CELL_M = 5e-3           # [m] ring width of the fill-height reading (the bucket's cell)

RUN = scene.Run("anchor")
p = RUN.p
RUN.setup_contacts()
R = p["cylinder_diameter_mm"] * 0.5e-3
H_fill = p["fill_height_mm"] * 1e-3
H_col = bed.COLUMN_FACTOR * H_fill
half = p["anchor_side_mm"] * 0.5e-3
r_tube = p["anchor_tube_diameter_mm"] * 0.5e-3
rim_top = rigs.ANCHOR_PLATE_Z + p["anchor_wall_mm"] * 1e-3
lift_to = H_fill + p["lift_clearance_mm"] * 1e-3        # plate height at the end of the lift
parts = rigs.anchor(p, wall_height=H_col, tube_height=H_col + lift_to)
RUN.add_mesh(*parts["cylinder"], "acrylic")
anchor = RUN.add_mesh(*parts["anchor"], "acrylic")


def in_cylinder(pts, r):
    rad = np.hypot(pts[:, 0], pts[:, 1])
    return bool(((rad + r < R) & (rad - r > r_tube) & (pts[:, 2] - r > rim_top) & (pts[:, 2] + r < H_col)).all())


n = fill.kernel_count(np.pi * R * R * H_fill, RUN.derived["clump_volume_m3"])
kernels = bed.pour_or_load(RUN, in_cylinder, (-R, -R, rim_top), (R, R, H_col), n)
lift = TranslationEngine(ids=list(anchor), translationAxis=(0, 0, 1), velocity=0.0, label="anchor")
RUN.start(before_newton=[lift])

kernels, fill_stop = bed.settle_and_strike(RUN, kernels, H_fill)
fill_mass = bed.total_mass(kernels)
n_filled = len(kernels)
c, r = bed.spheres(kernels)
rings = np.append(np.arange(r_tube, R, FILL_CELL_M), R)   # fill height as in the bucket: the mean top surface
fill_height = float(np.average(surface.radial_surface(c, r, (0.0, 0.0), rings), weights=np.diff(rings ** 2)))
filled = {"fill_mass_kg": fill_mass, "n_clumps_filled": n_filled, "fill_height_mm": fill_height * 1e3,
          "fill_bulk_density_kg_m3": fill_mass / (np.pi * (R * R - r_tube * r_tube) * fill_height),
          "fill_stopped_by": fill_stop, "fill_sim_time_s": O.time}
bed.stop_if_fill_only(RUN, kernels, filled)

# ---- lift the anchor clear of the bed
lift.velocity = p["lift_speed_m_s"]
t_lift = O.time
chunk = max(1, int(0.01 / O.dt))
plate_z = rigs.ANCHOR_PLATE_Z
while plate_z < lift_to:
    RUN.advance(chunk)
    RUN.check_time("lifting")
    plate_z = rigs.ANCHOR_PLATE_Z + (O.time - t_lift) * p["lift_speed_m_s"]
lift.velocity = 0.0
lift_time = O.time - t_lift


def on_anchor(x, y, z):
    return abs(x) < half + 0.01 and abs(y) < half + 0.01 and z > plate_z


heap, rest = bed.split(kernels, on_anchor)
bed.remove(rest)
stopped_by = bed.settle(RUN, heap, p["ke_stop_j_per_kg"], p["time_cap_s"], min_s=0.1)
heap, fallen = bed.split(heap, on_anchor)              # kernels that rolled off the plate since
bed.remove(fallen)

bed.snapshot(RUN.out / "particles.vtk", heap)
for name, mesh in parts.items():
    export.write_mesh(RUN.out / f"geometry_{name}.vtk", *mesh)
c, r = bed.spheres(heap)
rim = p["anchor_wall_mm"] * 1e-3                       # heights are read above the rim: the heap proper
fit = angles.heap_angles(c, r, (0.0, 0.0), half, floor=plate_z + rim, tube_radius=r_tube)
lab = RUN.cfg["lab"]
RUN.finish({
    "aor_deg": fit["mean_deg"], "aor_positions_deg": fit["angles_deg"],
    "aor_fit_methods": [f["method"] for f in fit["fits"]],
    "mse_deg2": mse.anchor_mse(fit["angles_deg"], lab["anchor_aor_deg"]),
    "heap_mass_kg": bed.total_mass(heap), "n_clumps": len(heap), **filled,
    "lift_sim_time_s": lift_time, "heap_stopped_by": stopped_by})
