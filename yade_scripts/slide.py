"""Incline check of sliding friction: a kernel lying flat on a plate of
`target` material; after it has settled, gravity is tilted by incline_deg
(the same as tilting the plate). Below atan(mu_s) it stays; above it slides
with a = g (sin theta - mu_s cos theta). The default 5-sphere kernel rests on
three spheres, so it cannot roll instead of sliding.

Run: ./study run-one slide --set incline_deg=10 --out DIR
"""
import math

import numpy as np
from yade import O, Quaternion

from core.names import SURFACE_PAIR
from geometry import meshes
from yade_scripts import scene


class Slide(scene.Rig):
    """A kernel lying flat on a plate; gravity tilted by incline_deg after it settled."""

    def build(self):
        run, p = self.scene, self.p
        run.setup_contacts()
        run.add_mesh(*meshes.plate((0.1, 0, 0), 0.4), p["target"])
        flat = Quaternion((1, 0, 0), math.pi / 2)             # depth axis (template y) vertical: lying on its face
        self.kid = run.add_clump((0, 0, run.template[:, 3].max() + 2e-4), flat)
        run.start()

    def run(self):
        """Settle, tilt gravity, record the down-slope displacement every 5 ms for observe_s."""
        p = self.p
        self.scene.advance(int(p["settle_s"] / O.dt))
        s = self.state = O.bodies[self.kid].state
        g = self.scene.setup["numerics"]["gravity_m_s2"]
        theta = math.radians(p["incline_deg"])
        newton = [e for e in O.engines if e.label == "newton"][0]
        newton.gravity = (g * math.sin(theta), 0, -g * math.cos(theta))   # down-slope = +x
        x0, t0 = s.pos[0], O.time
        self.t, self.x = [], []
        chunk = max(1, int(5e-3 / O.dt))
        while O.time - t0 < p["observe_s"]:
            self.scene.advance(chunk)
            self.t.append(O.time - t0)
            self.x.append(s.pos[0] - x0)

    def measure(self):
        """Displacement and acceleration (quadratic fit) against g (sin theta - mu_s cos theta)."""
        p = self.p
        g = self.scene.setup["numerics"]["gravity_m_s2"]
        theta = math.radians(p["incline_deg"])
        mu = p[f"{SURFACE_PAIR[p['target']]}_stat"]
        a_pred = max(0.0, g * (math.sin(theta) - mu * math.cos(theta)))
        t, x = np.array(self.t), np.array(self.x)
        a_fit = 2 * np.polyfit(t, x, 2)[0]                    # x = x0 + v0 t + a t^2 / 2
        return {"target": p["target"], "incline_deg": p["incline_deg"], "mu_s": mu,
                "friction_angle_deg": math.degrees(math.atan(mu)), "displacement_mm": float(x[-1] * 1e3),
                "slid": bool(x[-1] > 1e-3), "accel_m_s2": float(a_fit), "accel_predicted_m_s2": a_pred,
                "spin_rad_s": float(self.state.angVel.norm())}


if __name__ == "__main__":
    scene.main(Slide)
