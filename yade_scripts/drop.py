"""Drop test (§Coefficient of restitution): one kernel dropped from
drop_height_mm onto a flat plate of `target` material, or (target = bed) onto
a fixed layer of 1-sphere kernels. The kernel falls tip down with its axis
vertical, so the impact is central. Measured like the lab:
restitution = sqrt(h_max / h_initial) of the lowest point of the kernel, plus
the velocity ratio at separation.

Run: ./study run-one drop [--shape 1] [--set target=bed] --out DIR
"""
import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[1]))

from yade import O  # noqa: E402

from geometry import meshes  # noqa: E402
from yade_scripts import clumps, scene  # noqa: E402
from studylib.params import SURFACE_PAIR  # noqa: E402

RUN = scene.Run("drop")
p = RUN.p
target = p["target"]
bed_r = float(clumps.template(RUN.cfg, 1)[0, 3])     # bed kernels: the 1-sphere template [m]
RUN.setup_contacts(extra_radii=[bed_r] if target == "bed" else [])

if target == "bed":
    for k in range(7):                               # hexagonal patch: centre + 6 neighbours
        a = k * math.pi / 3
        xy = (0.0, 0.0) if k == 0 else (2.02 * bed_r * math.cos(a), 2.02 * bed_r * math.sin(a))
        b = RUN.add_clump((xy[0], xy[1], -bed_r), template=[[0.0, 0.0, 0.0, bed_r]])
        O.bodies[b].state.blockedDOFs = "xyzXYZ"
        O.bodies[b].dynamic = False
else:
    RUN.add_mesh(*meshes.plate((0, 0, 0), 0.2), target)

tip = -(RUN.template[:, 2] - RUN.template[:, 3]).min()   # template origin to its lowest point [m]
h0 = p["drop_height_mm"] * 1e-3
kid = RUN.add_clump((0, 0, h0 + tip))             # surface (plate or bed top) at z = 0
RUN.start()

state = O.bodies[kid].state
spheres = list(O.bodies[kid].shape.members) if O.bodies[kid].isClump else [kid]
z_start = state.pos[2]
z_touch = v_in = v_out = None
z_max = -1.0
while O.time < p["duration_cap_s"]:
    v_before = state.vel[2]                          # the first contact step is already damped
    O.step()
    touching = any(i.isReal for s in spheres for i in O.interactions.withBody(s))
    if touching and z_touch is None:
        z_touch, v_in = state.pos[2], v_before
    if z_touch is not None and not touching and v_out is None:
        v_out = state.vel[2]
    if v_out is not None:
        z_max = max(z_max, state.pos[2])
        if state.vel[2] < 0:
            break
if v_out is None:
    raise RuntimeError(f"no rebound within duration_cap_s = {p['duration_cap_s']} s")

pair = SURFACE_PAIR[target]
expected = p[f"{pair}_rest"]
e_height = math.sqrt(max(z_max - z_touch, 0.0) / (z_start - z_touch))
RUN.finish({"target": target, "pair": pair, "restitution": e_height, "restitution_velocity": -v_out / v_in,
            "restitution_expected": expected, "relative_error": e_height / expected - 1.0,
            "drop_height_mm": (z_start - z_touch) * 1e3, "rebound_height_mm": (z_max - z_touch) * 1e3,
            "impact_speed_m_s": -v_in})
