"""Drop test (§Coefficient of restitution): one kernel dropped from
drop_height_mm onto a flat plate of `target` material, or (target = bed) onto
a fixed layer of 1-sphere kernels. The kernel falls tip down with its axis
vertical, so the impact is central. Measured like the lab:
restitution = sqrt(h_max / h_initial) of the lowest point of the kernel, plus
the velocity ratio at separation.

Run: ./study run-one drop [--shape 1] [--set target=bed] --out DIR
"""
import math

from yade import O

from core.names import BED_SHAPE, SURFACE_PAIR
from geometry import meshes
from yade_scripts import scene


class Drop(scene.Rig):
    """One kernel above a plate of `target` material or a fixed bed of 1-sphere kernels."""

    def build(self):
        run, p = self.scene, self.p
        bed_r = float(run.clump(BED_SHAPE)[0, 3])          # bed kernels: the 1-sphere template [m]
        run.setup_contacts(extra_radii=[bed_r] if p["target"] == "bed" else [])
        if p["target"] == "bed":
            for k in range(7):                               # hexagonal patch: centre + 6 neighbours
                a = k * math.pi / 3
                xy = (0.0, 0.0) if k == 0 else (2.02 * bed_r * math.cos(a), 2.02 * bed_r * math.sin(a))
                b = run.add_clump((xy[0], xy[1], -bed_r), template=[[0.0, 0.0, 0.0, bed_r]])
                O.bodies[b].state.blockedDOFs = "xyzXYZ"
                O.bodies[b].dynamic = False
        else:
            run.add_mesh(*meshes.plate((0, 0, 0), 0.2), p["target"])
        tip = -(run.template[:, 2] - run.template[:, 3]).min()   # template origin to its lowest point [m]
        self.kid = run.add_clump((0, 0, p["drop_height_mm"] * 1e-3 + tip))   # surface (plate or bed top) at z = 0
        run.start()

    def run(self):
        """Fall, bounce, up to the top of the rebound (or duration_cap_s)."""
        state = O.bodies[self.kid].state
        spheres = list(O.bodies[self.kid].shape.members) if O.bodies[self.kid].isClump else [self.kid]
        self.z_start = state.pos[2]
        self.z_touch = self.v_in = self.v_out = None
        self.z_max = -1.0
        while O.time < self.p["duration_cap_s"]:
            v_before = state.vel[2]                          # the first contact step is already damped
            self.scene.advance(1)
            touching = any(i.isReal for s in spheres for i in O.interactions.withBody(s))
            if touching and self.z_touch is None:
                self.z_touch, self.v_in = state.pos[2], v_before
            if self.z_touch is not None and not touching and self.v_out is None:
                self.v_out = state.vel[2]
            if self.v_out is not None:
                self.z_max = max(self.z_max, state.pos[2])
                if state.vel[2] < 0:
                    break
        if self.v_out is None:
            raise RuntimeError(f"no rebound within duration_cap_s = {self.p['duration_cap_s']} s")

    def measure(self):
        """Restitution from the rebound height (as the lab) and from the velocities."""
        target = self.p["target"]
        pair = SURFACE_PAIR[target]
        expected = self.p[f"{pair}_rest"]
        z_touch = self.z_touch
        e_height = math.sqrt(max(self.z_max - z_touch, 0.0) / (self.z_start - z_touch))
        return {"target": target, "pair": pair, "restitution": e_height,
                "restitution_velocity": -self.v_out / self.v_in,
                "restitution_expected": expected, "relative_error": e_height / expected - 1.0,
                "drop_height_mm": (self.z_start - z_touch) * 1e3, "rebound_height_mm": (self.z_max - z_touch) * 1e3,
                "impact_speed_m_s": -self.v_in}


if __name__ == "__main__":
    scene.main(Drop)
