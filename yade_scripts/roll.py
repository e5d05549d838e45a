"""Rolling check: a 1-sphere kernel launched rolling without slip on a flat
plate of `target` material. With the constant-torque model (|M| = mu_r R Fn)
a rolling sphere (I = 2/5 m R^2) decelerates at a = 5/7 mu_r g and stops after
d = v0^2 / (2 a). Measured: the distance to rest and the deceleration from a
linear fit of the speed over the rolling phase.

Run: ./study run-one roll [--set target=steel_plate] [--set ca_roll=0.05] --out DIR
"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[1]))

import numpy as np  # noqa: E402
from yade import O  # noqa: E402

from geometry import meshes  # noqa: E402
from studylib.params import SURFACE_PAIR  # noqa: E402
from studylib.schema import ConfigError  # noqa: E402
from yade_scripts import scene  # noqa: E402

RUN = scene.Run("roll")
p = RUN.p
if len(RUN.template) != 1:
    raise ConfigError("shape", p["shape"], "1 (the rolling prediction 5/7 mu_r g holds for a sphere)")
RUN.setup_contacts()
R = float(RUN.template[0, 3])
RUN.add_mesh(*meshes.plate((0.3, 0, 0), 1.0), p["target"])
kid = RUN.add_clump((0, 0, R))
RUN.start()

RUN.advance(int(p["settle_s"] / O.dt))                # come to rest on the plate
s = O.bodies[kid].state
v0 = p["launch_speed_m_s"]
x0, t0 = s.pos[0], O.time
s.vel, s.angVel = (v0, 0, 0), (0, v0 / R, 0)
t, v, slip = [], [], []
chunk = max(1, int(2e-3 / O.dt))
while O.time - t0 < p["duration_cap_s"]:
    RUN.advance(chunk)
    t.append(O.time - t0)
    v.append(s.vel[0])
    slip.append(s.vel[0] - s.angVel[1] * R)
    if s.vel[0] < 1e-4:
        break

mu_r = p[f"{SURFACE_PAIR[p['target']]}_roll"]
g = RUN.cfg["numerics"]["gravity_m_s2"]
a_pred = 5.0 / 7.0 * mu_r * g
t, v = np.array(t), np.array(v)
rolling = (v > 0.1 * v0) & (v < 0.99 * v0) if v[-1] < 1e-4 else v > 0.1 * v0   # leave out the stop transient
a_fit = -np.polyfit(t[rolling], v[rolling], 1)[0]
d = s.pos[0] - x0
d_pred = v0 ** 2 / (2 * a_pred) if a_pred > 0 else None   # mu_r = 0: never stops
RUN.finish({"target": p["target"], "mu_r": mu_r, "launch_speed_m_s": v0,
            "distance_mm": d * 1e3, "distance_predicted_mm": d_pred and d_pred * 1e3,
            "distance_ratio": d_pred and d / d_pred, "stopped": bool(v[-1] < 1e-4),
            "decel_m_s2": a_fit, "decel_predicted_m_s2": a_pred,
            "decel_ratio": a_fit / a_pred if a_pred > 0 else None, "max_slip_m_s": float(np.abs(slip).max()),
            "stop_time_s": float(t[-1])})
