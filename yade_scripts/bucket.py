"""Bucket-discharged angle of repose (§Bucket-discharged AOR test, Fig. 2 left).

Acrylic box (length x width x height, x = 0 at the back wall, gate at
x = length), loosely filled: kernels rain in from a dilute cloud, settle
(kinetic-energy criterion) and are struck off at fill_height_mm. The gate is
lifted at gate_speed_m_s; grain leaving the box is counted and removed once
it is past the gate sill. When the flow has stopped (KE/mass < ke_stop, or
time_cap_s), the corn height is read on cell_mm cells along the length in
the middle band of the width (measure.surface.top_surface), the angle is
fitted over the sloping part (measure.angles.bucket_angle) and compared with
the lab profile by eq. 1 (measure.mse.bucket_mse).

Run: ./study run-one bucket --shape 2 --profile quick --set cc_stat=0.3 --out DIR
(`./study bench` drives the same functions.)
"""
import numpy as np
from yade import O, TranslationEngine

from core import names
from geometry import export, rigs
from physics import fill
from measure import angles, mse, surface
from yade_scripts import bed, scene

MIN_FLOW_S = 0.2             # [s] after the gate is clear, before the flow may count as stopped


class Bucket(scene.Rig):
    """The rig in the scene: box and gate facets, the kernels, the gate's lift engine."""

    def build(self):
        run, p = self.scene, self.p
        run.setup_contacts()
        self.L, self.W = p["length_mm"] * 1e-3, p["width_mm"] * 1e-3
        self.H_fill = p["fill_height_mm"] * 1e-3
        self.H_col = bed.COLUMN_FACTOR * self.H_fill
        self.parts = rigs.bucket(p, wall_height=self.H_col)
        run.add_mesh(*self.parts["box"], "acrylic")
        self.gate = run.add_mesh(*self.parts["gate"], "acrylic")
        n = fill.kernel_count(self.L * self.W * self.H_fill, run.derived["clump_volume_m3"])
        self.kernels = bed.pour_or_load(run, self.in_box, (0, 0, 0), (self.L, self.W, self.H_col), n)
        self.lift = TranslationEngine(ids=list(self.gate), translationAxis=(0, 0, 1), velocity=0.0, label="gate")
        run.start(before_newton=[self.lift])
        self.x_edges = np.arange(0.0, self.L + 1e-9, p["cell_mm"] * 1e-3)
        self.discharged, self.gate_open, self.t_open = 0.0, False, None

    def in_box(self, pts, r):
        return bool(((pts[:, 0] - r > 0) & (pts[:, 0] + r < self.L) & (pts[:, 1] - r > 0)
                     & (pts[:, 1] + r < self.W) & (pts[:, 2] - r > 0) & (pts[:, 2] + r < self.H_col)).all())

    def loose_fill(self):
        """Settle the poured kernels, strike off at the fill height, settle again; returns the fill record."""
        self.kernels, stop = bed.settle_and_strike(self.scene, self.kernels, self.H_fill)
        c, r = bed.spheres(self.kernels)
        height = float(np.mean(surface.top_surface(c, r, self.x_edges, (0.0, self.W))))
        mass = bed.total_mass(self.kernels)
        return {"fill_mass_kg": mass, "fill_height_mm": height * 1e3,
                "fill_bulk_density_kg_m3": mass / (self.L * self.W * height), "fill_stopped_by": stop,
                "fill_sim_time_s": O.time, "n_clumps_filled": len(self.kernels)}

    def open_gate(self):
        self.lift.velocity = self.p["gate_speed_m_s"]
        self.t_open = O.time
        self.t_clear = (self.H_fill + 0.02) / self.p["gate_speed_m_s"]     # gate bottom 20 mm above the fill

    def discharge_chunk(self, chunk):
        """Advance `chunk` steps; drop the gate once clear; count and remove grain past the sill."""
        self.scene.advance(chunk)
        self.scene.check_time("discharging")
        if not self.gate_open and O.time - self.t_open > self.t_clear:
            for i in self.gate:
                O.bodies.erase(i)
            self.scene.walls.remove(self.gate)
            self.lift.dead, self.gate_open = True, True
        self.kernels, gone = bed.split(self.kernels, lambda x, y, z: x < self.L + 0.01 and z > -0.02)
        self.discharged += bed.remove(gone)

    def band_profile(self):
        """Corn height [m] on the cells of the middle band."""
        c, r = bed.spheres(self.kernels)
        band = self.p["profile_band_mm"] * 1e-3
        return surface.top_surface(c, r, self.x_edges, (self.W / 2 - band / 2, self.W / 2 + band / 2))

    def discharge(self):
        """Discharge until the flow stops (KE/mass < ke_stop) or time_cap_s; returns what stopped it.

        self.series: [t since the gate opened [s], KE/mass [J/kg], discharged [kg], largest change
        of the band profile over the last 0.1 s [mm]] every 0.1 s, to show how the flow stopped."""
        chunk = max(1, int(0.01 / O.dt))
        self.series, last, k = [], self.band_profile(), 0
        while O.time - self.t_open < self.p["time_cap_s"]:
            self.discharge_chunk(chunk)
            ke = bed.kinetic_energy_per_kg(self.kernels)
            k += 1
            if k % 10 == 0:
                h = self.band_profile()
                self.series.append([O.time - self.t_open, ke, self.discharged, float(np.abs(h - last).max() * 1e3)])
                last = h
            if O.time - self.t_open > self.t_clear + MIN_FLOW_S and ke < self.p["ke_stop_j_per_kg"]:
                return "ke"
        return "time_cap"

    def run(self):
        """Loose fill (a save_fill run stops after it), gate lifted, discharge until the flow stops."""
        self.filled = self.loose_fill()
        bed.stop_if_fill_only(self.scene, self.kernels, self.filled)
        self.open_gate()
        self.stopped_by = self.discharge()

    def measure(self):
        """Height profile on the middle band [mm], angle, eq. 1 against the lab profile of params.json."""
        h = self.band_profile()
        x_mm = 0.5 * (self.x_edges[:-1] + self.x_edges[1:]) * 1e3
        h_mm = h * 1e3
        fit = angles.bucket_angle(x_mm * 1e-3, h, self.L, kernel_d=2 * self.scene.template[:, 3].max())
        h_ref = np.asarray(self.scene.lab["bucket_reference_h_mm"])
        return {"aor_deg": fit["angle_deg"], "aor_fit_r2": fit["r2"], "aor_fit_method": fit["method"],
                "aor_plateau_cells": fit["plateau_cells"], "flank_cells": fit["flank_cells"],
                "flank_len_kernels": fit["flank_len_kernels"], "flank_too_short": fit["flank_too_short"],
                "flank_reason": fit["reason"], "mse_mm2": mse.bucket_mse(h_mm, h_ref),
                "profile_x_mm": x_mm, "profile_h_mm": h_mm, "profile_lab_mm": h_ref, **self.filled,
                "n_clumps": len(self.kernels), "mass_in_box_kg": bed.total_mass(self.kernels),
                "mass_discharged_kg": self.discharged, "discharge_stopped_by": self.stopped_by,
                "discharge_sim_time_s": O.time - self.t_open, "discharge_series": self.series}

    def save(self, result):
        """profile.csv, particle and rig VTK files, result.json."""
        out = self.scene.out
        np.savetxt(out / names.PROFILE_CSV, np.column_stack([result["profile_x_mm"], result["profile_h_mm"],
                                                         result["profile_lab_mm"]]),
                   delimiter=",", header="x_mm,h_sim_mm,h_lab_mm", comments="", fmt="%.3f")
        bed.snapshot(out / names.SNAPSHOT, self.kernels)
        for name, mesh in self.parts.items():
            export.write_mesh(out / f"geometry_{name}.vtk", *mesh)
        return super().save(result)


if __name__ == "__main__":
    scene.main(Bucket)
