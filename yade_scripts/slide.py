"""Incline check of sliding friction: a kernel lying flat on a plate of
`target` material; after it has settled, gravity is tilted by incline_deg
(the same as tilting the plate). Below atan(mu_s) it stays; above it slides
with a = g (sin theta - mu_s cos theta). The default 5-sphere kernel rests on
three spheres, so it cannot roll instead of sliding.

Run: ./study run-one slide --set incline_deg=10 --out DIR
"""
import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[1]))

import numpy as np  # noqa: E402
from yade import O, Quaternion  # noqa: E402

from geometry import meshes  # noqa: E402
from studylib.params import SURFACE_PAIR  # noqa: E402
from yade_scripts import scene  # noqa: E402

RUN = scene.Run("slide")
p = RUN.p
RUN.setup_contacts()
RUN.add_mesh(*meshes.plate((0.1, 0, 0), 0.4), p["target"])
flat = Quaternion((1, 0, 0), math.pi / 2)             # depth axis (template y) vertical: lying on its face
kid = RUN.add_clump((0, 0, RUN.template[:, 3].max() + 2e-4), flat)
RUN.start()

RUN.advance(int(p["settle_s"] / O.dt))
s = O.bodies[kid].state
g = RUN.cfg["numerics"]["gravity_m_s2"]
theta = math.radians(p["incline_deg"])
newton = [e for e in O.engines if e.label == "newton"][0]
newton.gravity = (g * math.sin(theta), 0, -g * math.cos(theta))   # down-slope = +x
x0, t0 = s.pos[0], O.time
t, x = [], []
chunk = max(1, int(5e-3 / O.dt))
while O.time - t0 < p["observe_s"]:
    RUN.advance(chunk)
    t.append(O.time - t0)
    x.append(s.pos[0] - x0)

mu = p[f"{SURFACE_PAIR[p['target']]}_stat"]
a_pred = max(0.0, g * (math.sin(theta) - mu * math.cos(theta)))
t, x = np.array(t), np.array(x)
a_fit = 2 * np.polyfit(t, x, 2)[0]                    # x = x0 + v0 t + a t^2 / 2
RUN.finish({"target": p["target"], "incline_deg": p["incline_deg"], "mu_s": mu,
            "friction_angle_deg": math.degrees(math.atan(mu)), "displacement_mm": float(x[-1] * 1e3),
            "slid": bool(x[-1] > 1e-3), "accel_m_s2": float(a_fit), "accel_predicted_m_s2": a_pred,
            "spin_rad_s": float(s.angVel.norm())})
