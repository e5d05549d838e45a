"""Anchor-lifted angle of repose (§Anchor-lifted AOR test, Fig. 2 right).

Acrylic cylinder loosely filled around and over the anchor (square plate
with a low wall around its edge and a central tube) the same way as the
bucket. The anchor is lifted at lift_speed_m_s until the grain held on its plate
stands free of the bed (lift_until = "free") or its plate is lift_clearance_mm above
the fill; the grain held on it forms a heap. The rest
of the bed can no longer touch the heap and is removed, the heap settles
(KE/mass < ke_stop, or time_cap_s), and its angle is read at the 4 sides
(+x, +y, -x, -y) from side-view silhouettes between the tube and the plate
edge (measure.angles.heap_angles), the images the lab measured from.
eq. 2 against the lab mean (measure.mse.anchor_mse).

Run: ./study run-one anchor --shape 2 --profile quick --out DIR
"""
import numpy as np
from yade import O, TranslationEngine

from core import names
from geometry import export, rigs
from physics import fill
from measure import angles, mse, surface
from yade_scripts import bed, scene

FILL_CELL_M = 5e-3           # [m] ring width of the fill-height reading (the bucket's cell)
FREE_S = 0.1                 # [s] the heap stands free of the bed this long before a "free" lift ends (3 mm at 30 mm/s)


class Anchor(scene.Rig):
    """The rig in the scene: acrylic cylinder, anchor (plate, rim, tube) and its lift engine, the kernels."""

    def build(self):
        run, p = self.scene, self.p
        run.setup_contacts()
        self.R = p["cylinder_diameter_mm"] * 0.5e-3
        self.H_fill = p["fill_height_mm"] * 1e-3
        self.H_col = bed.COLUMN_FACTOR * self.H_fill
        self.half = p["anchor_side_mm"] * 0.5e-3
        self.r_tube = p["anchor_tube_diameter_mm"] * 0.5e-3
        self.rim_top = rigs.ANCHOR_PLATE_Z + p["anchor_wall_mm"] * 1e-3
        self.lift_to = self.H_fill + p["lift_clearance_mm"] * 1e-3        # plate height at the end of the lift
        self.parts = rigs.anchor(p, wall_height=self.H_col, tube_height=self.H_col + self.lift_to)
        run.add_mesh(*self.parts["cylinder"], "acrylic")
        anchor = run.add_mesh(*self.parts["anchor"], "acrylic")
        R = self.R
        n = fill.kernel_count(np.pi * R * R * self.H_fill, run.derived["clump_volume_m3"])
        self.kernels = bed.pour_or_load(run, self.in_cylinder, (-R, -R, self.rim_top), (R, R, self.H_col), n)
        self.lift = TranslationEngine(ids=list(anchor), translationAxis=(0, 0, 1), velocity=0.0, label="anchor")
        run.start(before_newton=[self.lift])

    def in_cylinder(self, pts, r):
        rad = np.hypot(pts[:, 0], pts[:, 1])
        return bool(((rad + r < self.R) & (rad - r > self.r_tube) & (pts[:, 2] - r > self.rim_top)
                     & (pts[:, 2] + r < self.H_col)).all())

    def loose_fill(self):
        """Settle, strike off, settle again; returns the fill record (height: the area-weighted
        mean top surface on 5 mm rings, as the bucket's)."""
        R, r_tube = self.R, self.r_tube
        self.kernels, fill_stop = bed.settle_and_strike(self.scene, self.kernels, self.H_fill)
        fill_mass = bed.total_mass(self.kernels)
        c, r = bed.spheres(self.kernels)
        rings = np.append(np.arange(r_tube, R, FILL_CELL_M), R)
        height = float(np.average(surface.radial_surface(c, r, (0.0, 0.0), rings), weights=np.diff(rings ** 2)))
        return {"fill_mass_kg": fill_mass, "n_clumps_filled": len(self.kernels), "fill_height_mm": height * 1e3,
                "fill_bulk_density_kg_m3": fill_mass / (np.pi * (R * R - r_tube * r_tube) * height),
                "fill_stopped_by": fill_stop, "fill_sim_time_s": O.time}

    def lift_anchor(self):
        """Lift the anchor at lift_speed_m_s until its plate is lift_clearance_mm above the fill or, with
        lift_until = "free", as soon as the heap has stood free of the bed for FREE_S (no kernel on the plate
        touching one off it; a kernel on the plate cannot reach the cylinder wall): lifting further only moves
        the heap at constant speed, out of the bed's reach. Either way heap_free_s records from when on [s
        of the lift] the heap stood free (None: the bed still touched it when it was removed)."""
        run, speed = self.scene, self.p["lift_speed_m_s"]
        self.lift.velocity = speed
        t_lift, free_since = O.time, None
        chunk = max(1, int(0.01 / O.dt))
        self.plate_z = rigs.ANCHOR_PLATE_Z
        while self.plate_z < self.lift_to:
            run.advance(chunk)
            self.plate_z = rigs.ANCHOR_PLATE_Z + (O.time - t_lift) * speed
            contacts = self.heap_bed_contacts()
            free_since = (O.time if free_since is None else free_since) if contacts == 0 else None
            run.check_time(f"lifting ({contacts} heap-bed contacts)")
            if self.p["lift_until"] == "free" and free_since is not None and O.time - free_since >= FREE_S:
                break
        self.lift.velocity = 0.0
        self.lift_time = O.time - t_lift
        self.lift_ended_by = "height" if self.plate_z >= self.lift_to else "free"
        self.heap_free_s = None if free_since is None else free_since - t_lift

    def heap_bed_contacts(self):
        """Real contacts between a kernel on the plate (on_anchor) and a kernel off it."""
        kernels = set(self.kernels)
        on = {i for i in kernels if self.on_anchor(*O.bodies[i].state.pos)}
        n = 0
        for it in O.interactions:
            if it.isReal:
                a, b = (bed.kernel_of(i, kernels) for i in (it.id1, it.id2))
                n += a is not None and b is not None and (a in on) != (b in on)
        return n

    def on_anchor(self, x, y, z):
        return abs(x) < self.half + 0.01 and abs(y) < self.half + 0.01 and z > self.plate_z

    def run(self):
        """Loose fill (a save_fill run stops after it), lift, the bed off the anchor removed, the heap settled."""
        self.filled = self.loose_fill()
        bed.stop_if_fill_only(self.scene, self.kernels, self.filled)
        self.lift_anchor()
        heap, rest = bed.split(self.kernels, self.on_anchor)
        bed.remove(rest)
        self.stopped_by = bed.settle(self.scene, heap, self.p["ke_stop_j_per_kg"], self.p["time_cap_s"], min_s=0.1)
        self.heap, fallen = bed.split(heap, self.on_anchor)              # kernels that rolled off the plate since
        bed.remove(fallen)

    def measure(self):
        """Angles at the 4 sides from the silhouettes above the rim, eq. 2 against the lab AOR of params.json."""
        c, r = bed.spheres(self.heap)
        rim = self.p["anchor_wall_mm"] * 1e-3                       # heights are read above the rim: the heap proper
        available = self.filled["fill_height_mm"] * 1e-3 - self.rim_top   # fill that stood above the rim
        fit = angles.heap_angles(c, r, (0.0, 0.0), self.half, floor=self.plate_z + rim, tube_radius=self.r_tube,
                                 kernel_d=2 * self.scene.template[:, 3].max(), fill_height_m=available)
        return {"aor_deg": fit["mean_deg"], "aor_positions_deg": fit["angles_deg"],
                "saturated": fit["saturated"], "saturation_reason": fit["saturation_reason"],
                "apex_height_mm": fit["apex_height_m"] * 1e3, "available_mm": available * 1e3,
                "flank_len_kernels": min(fit["flank_len_kernels"]),
                "aor_fit_methods": [f["method"] for f in fit["fits"]],
                "mse_deg2": mse.anchor_mse(fit["angles_deg"], self.scene.lab["anchor_aor_deg"]),
                "heap_mass_kg": bed.total_mass(self.heap), "n_clumps": len(self.heap), **self.filled,
                "lift_sim_time_s": self.lift_time, "lift_ended_by": self.lift_ended_by,
                "heap_free_s": self.heap_free_s, "heap_stopped_by": self.stopped_by}

    def save(self, result):
        """Particle and rig VTK files, result.json."""
        bed.snapshot(self.scene.out / names.SNAPSHOT, self.heap)
        for name, mesh in self.parts.items():
            export.write_mesh(self.scene.out / f"geometry_{name}.vtk", *mesh)
        return super().save(result)


if __name__ == "__main__":
    scene.main(Anchor)
