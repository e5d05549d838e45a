"""Grain auger validation rig (§Grain auger test, §Validation of DEM grain flow
simulation, Fig. 3, Table 4).

Horizontal auger (geometry.auger): tube, helical flight and shaft of smooth
steel (the screw, or the user's STL given as screw_stl); the screw turns at
`rpm` about the axis so that grain moves to the open outlet, which discharges
onto a steel plate. Flood feed: every 20 ms the top
slab of the hopper over the intake is refilled (random sequential addition
clear of the grain already there) with at most feed_rate_kg_s worth of
kernels, so the intake never runs empty. The hopper is only as deep as
hopper_height_mm: how far a deeper flooded column would raise the intake's
fill is not modelled (hopper_height_mm is an assumption).

Measured: mass past the outlet against time, read at sample_hz like the lab
scale; steady mass flow = slope of a line over the steady part
(postproc.massflow.steady_rate) with its R2; the pile on the plate when the
discharged mass reaches each of pile_masses_kg (snapshot + angle,
postproc.angles.pile_angle; kernels in flight, i.e. faster than 0.3 m/s or
touching nothing, are left out). After the last pile mass, or throughout with
keep_pile = "no", kernels are removed once counted (the mass flow alone does
not need the pile). Printed beside: the
analytic volumetric capacity (swept annulus x pitch x speed x T1 bulk density).

Run: ./study run-one auger --shape 2 --profile quick --set rpm=450 --out DIR
"""
import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[1]))

import numpy as np  # noqa: E402
from yade import O, RotationEngine  # noqa: E402

from geometry import auger as auger_mesh  # noqa: E402
from geometry import export  # noqa: E402
from postproc import angles, massflow  # noqa: E402
from studylib.config import data_path  # noqa: E402
from yade_scripts import bed, scene  # noqa: E402

FEED_S = 0.02                # [s] hopper refill and bookkeeping interval
SLAB_M = 0.04                # [m] height of the hopper's top slab that is refilled
IN_FLIGHT_M_S = 0.3          # [m/s] kernels faster than this are falling, not part of the pile

RUN = scene.Run("auger")
p = RUN.p
RUN.setup_contacts()
hopper_top = p["hopper_height_mm"] * 1e-3
parts, info = auger_mesh.build(p, hopper_height=hopper_top, plate_drop=p["plate_drop_mm"] * 1e-3,
                               plate_size=p["plate_size_mm"] * 1e-3)
if p["screw_stl"]:                                      # the user's screw replaces the built one
    parts["screw"] = auger_mesh.from_stl(data_path(RUN.cfg, p["screw_stl"]), p["stl_scale"])
screw = RUN.add_mesh(*parts["screw"], "smooth_steel")
RUN.add_mesh(*parts["tube"], "smooth_steel")
RUN.add_mesh(*parts["hopper"], "smooth_steel")
RUN.add_mesh(*parts["plate"], "steel_plate")
L, R = info["length_m"], p["tube_inner_diameter_mm"] * 0.5e-3
intake = p["intake_length_mm"] * 1e-3
half_w = R * math.sin(math.radians(60.0))              # hopper half width (geometry.auger default opening)
plate_z = info["plate_z_m"]
omega = p["rpm"] * 2 * math.pi / 60
spin = RotationEngine(ids=list(screw), rotationAxis=info["conveying_spin_axis"], angularVelocity=omega,
                      rotateAroundZero=True, zeroPoint=(0, 0, 0), label="screw")
RUN.start(before_newton=[spin])
for name, mesh in parts.items():
    export.write_mesh(RUN.out / f"geometry_{name}.vtk", *mesh)

slab_lo = np.array([0.0, -half_w, hopper_top - SLAB_M])
slab_hi = np.array([intake, half_w, hopper_top])
per_refill = max(1, int(p["feed_rate_kg_s"] * FEED_S / RUN.clump_mass))


def in_slab(pts, r):
    return bool(((pts - r[:, None] > slab_lo) & (pts + r[:, None] < slab_hi)).all())


def refill(kernels):
    """Insert kernels into the free space of the hopper's top slab."""
    c, r = bed.spheres([i for i in kernels if O.bodies[i].state.pos[2] > slab_lo[2] - 0.02])
    return bed.pour(RUN, in_slab, slab_lo, slab_hi, per_refill, existing=(c, r))


kernels, counted = [], set()
discharged, t_series, m_series = 0.0, [], []
targets = sorted(p["pile_masses_kg"])
keep = p["keep_pile"] == "yes"
piles, n_max = {}, 0
while O.time < p["time_cap_s"]:
    kernels += refill(kernels)
    n_max = max(n_max, len(kernels))
    RUN.advance(max(1, int(FEED_S / O.dt)))
    RUN.check_time("conveying")
    lost, landed = [], []
    for i in kernels:
        x, y, z = O.bodies[i].state.pos
        if i not in counted and x > L:
            counted.add(i)
            discharged += O.bodies[i].state.mass
        if z < plate_z - 0.05:
            lost.append(i)                                  # fell off the plate
        elif i in counted and not (keep and len(piles) < len(targets)) and z < -R:
            landed.append(i)                                # counted; the pile is no longer needed
    gone = set(lost + landed)
    bed.remove(gone)
    kernels = [i for i in kernels if i not in gone]
    t_series.append(O.time)
    m_series.append(discharged)
    while keep and len(piles) < len(targets) and discharged >= targets[len(piles)]:
        pile = [i for i in kernels if i in counted and O.bodies[i].state.pos[2] < -R
                and O.bodies[i].state.vel.norm() < IN_FLIGHT_M_S and bed.touching(i)]
        name = f"{targets[len(piles)]:.6g}"
        if not pile:                                        # everything discharged is still in the air
            piles[name] = {"t_s": O.time, "aor_deg": None, "n_kernels": 0, "file": None}
            continue
        bed.snapshot(RUN.out / f"pile_{name}.vtk", pile)
        c, r = bed.spheres(pile)
        fit = angles.pile_angle(c, r, floor=plate_z)
        piles[name] = {"t_s": O.time, "aor_deg": fit["angle_deg"], "height_m": fit["height_m"],
                       "base_radius_m": fit["base_radius_m"], "n_kernels": len(pile), "file": f"pile_{name}.vtk"}

t_scale, m_scale = massflow.resample(t_series, m_series, p["sample_hz"])
flow = massflow.steady_rate(t_scale, m_scale)
bulk = RUN.cfg["kernel"]["bulk_density_kg_m3"][0]
cap = massflow.capacity(p["flight_diameter_mm"] * 1e-3, p["shaft_diameter_mm"] * 1e-3, p["pitch_mm"] * 1e-3,
                        p["rpm"], bulk)
RUN.finish({
    "rpm": p["rpm"], "mass_flow_kg_s": flow["rate_kg_s"], "mass_flow_r2": flow["r2"],
    "fit_window_s": flow["window_s"], "fit_method": flow["method"],
    "mass_series": [[float(a), float(b)] for a, b in zip(t_scale, m_scale)],
    "mass_discharged_kg": discharged,
    "pile_aor_deg": {k: v["aor_deg"] for k, v in piles.items()}, "piles": piles,
    "pile_snapshots": {k: v["file"] for k, v in piles.items() if v["file"]},
    "pile_masses_not_reached_kg": targets[len(piles):] if keep else targets,
    "n_clumps_max": n_max, "capacity_estimate_kg_s": cap, "capacity_bulk_density_kg_m3": bulk,
    "volumetric_efficiency": flow["rate_kg_s"] / cap if cap > 0 else None,
    "swept_volume_per_turn_m3": info["swept_volume_per_turn_m3"], "facets": info["facets"]})
