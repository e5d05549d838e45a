"""Rolling check: a kernel at rest on a flat plate of `target` material, launched
rolling without slip about the line through its contact points (a 1-sphere
kernel: the horizontal line through its one contact, across the launch; a
2-sphere kernel lies on both spheres and rolls like a cone, in a circle).

With the constant-torque model each contact k resists with |M_k| = mu_r Fn_k R_k,
so the angular speed about the contact line falls at the constant rate
alpha = mu_r sum_k Fn_k R_k / I_line (energy balance; I_line: the kernel's moment
of inertia about that line, Fn_k its static contact loads). R_k is the lever of
[numerics] rolling_model: the touching sphere's radius (cdt) or the distance
from the contact point to the kernel's centre of mass (edem_standard). For a
sphere both give a = alpha R = 5/7 mu_r g and a stop after d = v0^2 / (2 a).
Measured: the decelerations from linear fits over the rolling phase, the path
length to rest.

Run: ./study run-one roll [--shape 2] [--set target=steel_plate] [--set ca_roll=0.05] --out DIR
"""
import numpy as np
from yade import O, Vector3

from core.names import SURFACE_PAIR
from geometry import meshes
from yade_scripts import scene

TOUCH_M = 1e-4               # [m] a member sphere within this of the plate touches it


def members(kid):
    """Member sphere bodies of kernel `kid` (the kernel itself when it is one sphere)."""
    b = O.bodies[kid]
    return [O.bodies[i] for i in b.shape.members.keys()] if b.isClump else [b]


class Roll(scene.Rig):
    """One kernel lying on a plate, then launched rolling without slip about its contact line."""

    def build(self):
        run = self.scene
        run.setup_contacts()
        run.add_mesh(*meshes.plate((0.3, 0, 0), 1.0), self.p["target"])
        tpl = run.template
        if len(tpl) == 1:
            self.kid = run.add_clump((0, 0, float(tpl[0, 3])))
        else:                             # long axis (template z) along y, dropped by a hair onto the plate
            c = np.column_stack([tpl[:, 0], tpl[:, 2], tpl[:, 1]])
            self.kid = run.add_clump((0, 0, float((tpl[:, 3] - c[:, 2]).max()) + 2e-4),
                                     template=np.column_stack([c, tpl[:, 3]]))
        run.start()

    def contacts(self):
        """Touching member spheres as (contact point, its sphere radius) pairs, lowest first."""
        out = [(m.state.pos - Vector3(0, 0, m.shape.radius), m.shape.radius) for m in members(self.kid)
               if m.state.pos[2] - m.shape.radius < TOUCH_M]
        return sorted(out, key=lambda c: c[0][2])

    def prediction(self):
        """Contact line (point, unit vector), COM distance to it [m] and the predicted angular
        deceleration [rad/s^2] from the kernel at rest: loads from statics along the line."""
        s, mu_r = self.state, self.mu_r
        touch = self.contacts()
        if len(touch) not in (1, 2):
            raise SystemExit(f"roll: the kernel rests on {len(touch)} spheres; a rolling check needs 1 or 2")
        com, g = s.pos, self.scene.setup["numerics"]["gravity_m_s2"]
        p1 = touch[0][0]
        e = Vector3(0, 1, 0) if len(touch) == 1 else (touch[1][0] - p1).normalized()
        foot = p1 + e * (com - p1).dot(e)                          # COM's projection on the line
        d = (com - foot).norm()
        if len(touch) == 1:
            loads = [s.mass * g]
        else:                                                      # lever rule along the line
            span = (touch[1][0] - p1).norm()
            w2 = (foot - p1).dot(e) / span
            loads = [s.mass * g * (1 - w2), s.mass * g * w2]
        edem = self.scene.rolling_model() == "edem_standard"
        levers = [(p - com).norm() if edem else r for p, r in touch]
        rot = s.ori.toRotationMatrix()
        i_line = sum(s.inertia[j] * rot.col(j).dot(e) ** 2 for j in range(3)) + s.mass * d * d
        self.levers, self.loads = levers, loads
        return p1, e, d, mu_r * sum(f * lev for f, lev in zip(loads, levers)) / i_line

    def run(self):
        """Settle, launch with COM speed launch_speed_m_s, record speeds and slip every 2 ms until it stops."""
        p = self.p
        self.mu_r = p[f"{SURFACE_PAIR[p['target']]}_roll"]
        self.scene.advance(int(p["settle_s"] / O.dt))                # come to rest on the plate
        s = self.state = O.bodies[self.kid].state
        p1, e, self.d, self.alpha_pred = self.prediction()
        v0 = p["launch_speed_m_s"]
        s.angVel = e * (v0 / self.d)
        s.vel = s.angVel.cross(s.pos - p1)
        if O.bodies[self.kid].isClump:           # YADE turns a clump by its angular momentum
            rot = s.ori.toRotationMatrix()
            s.angMom = rot * Vector3(*[s.inertia[j] * rot.col(j).dot(s.angVel) for j in range(3)])
        t0, last = O.time, Vector3(s.pos)
        self.t, self.v, self.w, self.slip, self.path = [], [], [], [], 0.0
        chunk = max(1, int(2e-3 / O.dt))
        while O.time - t0 < p["duration_cap_s"]:
            self.scene.advance(chunk)
            self.path += (s.pos - last).norm()
            last = Vector3(s.pos)
            self.t.append(O.time - t0)
            self.v.append(s.vel.norm())
            self.w.append(s.angVel.norm())
            self.slip.append(max((s.vel + s.angVel.cross(c - s.pos)).norm() for c, _ in self.contacts()))
            if self.v[-1] < 1e-4:
                break

    def measure(self):
        """Decelerations (linear fits over the rolling phase) and path length against the constant-torque prediction."""
        p, d = self.p, self.d
        v0 = p["launch_speed_m_s"]
        a_pred = self.alpha_pred * d
        t, v, w = np.array(self.t), np.array(self.v), np.array(self.w)
        stopped = bool(v[-1] < 1e-4)
        rolling = (v > 0.1 * v0) & (v < 0.99 * v0) if stopped else v > 0.1 * v0   # leave out the stop transient
        a_fit = -np.polyfit(t[rolling], v[rolling], 1)[0]
        alpha_fit = -np.polyfit(t[rolling], w[rolling], 1)[0]
        d_pred = v0 ** 2 / (2 * a_pred) if a_pred > 0 else None   # mu_r = 0: never stops
        return {"target": p["target"], "mu_r": self.mu_r, "launch_speed_m_s": v0,
                "distance_mm": self.path * 1e3, "distance_predicted_mm": d_pred and d_pred * 1e3,
                "distance_ratio": d_pred and self.path / d_pred, "stopped": stopped,
                "decel_m_s2": a_fit, "decel_predicted_m_s2": a_pred,
                "decel_ratio": a_fit / a_pred if a_pred > 0 else None,
                "ang_decel_rad_s2": alpha_fit, "ang_decel_predicted_rad_s2": self.alpha_pred,
                "rolling_model": self.scene.rolling_model(),
                "levers_mm": [lev * 1e3 for lev in self.levers], "contact_loads_n": self.loads,
                "com_to_line_mm": d * 1e3,
                "max_slip_m_s": float(np.abs(self.slip).max()), "stop_time_s": float(t[-1])}


if __name__ == "__main__":
    scene.main(Roll)
