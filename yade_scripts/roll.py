"""Rolling check: a 1-sphere kernel launched rolling without slip on a flat
plate of `target` material. With the constant-torque model (|M| = mu_r R Fn)
a rolling sphere (I = 2/5 m R^2) decelerates at a = 5/7 mu_r g and stops after
d = v0^2 / (2 a). Measured: the distance to rest and the deceleration from a
linear fit of the speed over the rolling phase.

Run: ./study run-one roll [--set target=steel_plate] [--set ca_roll=0.05] --out DIR
"""
import numpy as np
from yade import O

from core.names import SURFACE_PAIR
from geometry import meshes
from yade_scripts import scene


class Roll(scene.Rig):
    """A 1-sphere kernel at rest on a plate, then launched rolling without slip."""

    def build(self):
        run, p = self.scene, self.p
        run.setup_contacts()
        self.R = float(run.template[0, 3])
        run.add_mesh(*meshes.plate((0.3, 0, 0), 1.0), p["target"])
        self.kid = run.add_clump((0, 0, self.R))
        run.start()

    def run(self):
        """Settle, launch at launch_speed_m_s, record speed and slip every 2 ms until it stops."""
        p, R = self.p, self.R
        self.scene.advance(int(p["settle_s"] / O.dt))                # come to rest on the plate
        s = self.state = O.bodies[self.kid].state
        v0 = p["launch_speed_m_s"]
        self.x0, t0 = s.pos[0], O.time
        s.vel, s.angVel = (v0, 0, 0), (0, v0 / R, 0)
        self.t, self.v, self.slip = [], [], []
        chunk = max(1, int(2e-3 / O.dt))
        while O.time - t0 < p["duration_cap_s"]:
            self.scene.advance(chunk)
            self.t.append(O.time - t0)
            self.v.append(s.vel[0])
            self.slip.append(s.vel[0] - s.angVel[1] * R)
            if s.vel[0] < 1e-4:
                break

    def measure(self):
        """Deceleration (linear fit over the rolling phase) and distance against 5/7 mu_r g."""
        p = self.p
        v0 = p["launch_speed_m_s"]
        mu_r = p[f"{SURFACE_PAIR[p['target']]}_roll"]
        g = self.scene.setup["numerics"]["gravity_m_s2"]
        a_pred = 5.0 / 7.0 * mu_r * g
        t, v = np.array(self.t), np.array(self.v)
        rolling = (v > 0.1 * v0) & (v < 0.99 * v0) if v[-1] < 1e-4 else v > 0.1 * v0   # leave out the stop transient
        a_fit = -np.polyfit(t[rolling], v[rolling], 1)[0]
        d = self.state.pos[0] - self.x0
        d_pred = v0 ** 2 / (2 * a_pred) if a_pred > 0 else None   # mu_r = 0: never stops
        return {"target": p["target"], "mu_r": mu_r, "launch_speed_m_s": v0,
                "distance_mm": d * 1e3, "distance_predicted_mm": d_pred and d_pred * 1e3,
                "distance_ratio": d_pred and d / d_pred, "stopped": bool(v[-1] < 1e-4),
                "decel_m_s2": a_fit, "decel_predicted_m_s2": a_pred,
                "decel_ratio": a_fit / a_pred if a_pred > 0 else None,
                "max_slip_m_s": float(np.abs(self.slip).max()), "stop_time_s": float(t[-1])}


if __name__ == "__main__":
    scene.main(Roll)
