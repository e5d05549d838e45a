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
(measure.massflow.steady_rate: the rule of steady_window_s and steady_tol) with
its R2; the run ends once the flow is steady and every pile is taken, or at
time_cap_s. Piles (keep_pile): "yes" takes the pile on the plate when the
discharged mass reaches each of pile_masses_kg, as it is poured (the lab's
images; snapshot + angle, measure.angles.pile_angle; kernels in flight, i.e.
faster than 0.3 m/s or touching nothing, are left out); "settled" does the same
up to the last mass, then closes the pile (kernels counted later are removed
past the outlet) and, once the flow is steady, stops the screw, removes all
but the pile and measures it at rest (at most SETTLE_CAP_S); "no" removes
kernels once counted (the mass flow alone does not need the pile), as "yes"
does after the last mass; "stream" is "no" that also records the outlet stream
(physics.stream: every kernel in its state when it is first seen record_drop_mm
below the outlet's lower edge, falling free of the tube and of the kernels still
pushed out of it) and runs until the flow has been steady for record_s, then
writes the steady part to stream.npz, the input of the pile rig
(yade_scripts/pile.py).
Printed beside: the
analytic volumetric capacity (swept annulus x pitch x speed x T1 bulk density).

Run: ./study run-one auger --shape 2 --profile quick --set rpm=450 --out DIR
"""
import math

import numpy as np
from yade import O, RotationEngine

from core import names
from geometry import auger as auger_mesh
from geometry import export
from measure import angles, massflow
from physics import stream
from yade_scripts import bed, scene

FEED_S, SLAB_M = auger_mesh.FEED_S, auger_mesh.SLAB_M
AT_REST_M_S = 0.05           # [m/s] a settled pile: kernels slower than this are at rest
AT_REST_SHARE = 0.99         # a settled pile is at rest when this share of its kernels is
SETTLE_CAP_S = 1.0           # [s] the longest a closed pile is left to settle
PILE_MODES = ("yes", "settled")   # keep_pile values that take piles


class Auger(scene.Rig):
    """The rig in the scene: screw (turning), tube, hopper and steel plate, the flood feed."""

    def build(self):
        run, p = self.scene, self.p
        run.setup_contacts()
        hopper_top = p["hopper_height_mm"] * 1e-3
        self.parts, self.info = auger_mesh.build(p, hopper_height=hopper_top, plate_drop=p["plate_drop_mm"] * 1e-3,
                                                 plate_size=p["plate_size_mm"] * 1e-3)
        if p["screw_stl"]:                                      # the user's screw replaces the built one
            self.parts["screw"] = auger_mesh.from_stl(run.setup["screw_stl_path"], p["stl_scale"])
        screw = run.add_mesh(*self.parts["screw"], "smooth_steel")
        run.add_mesh(*self.parts["tube"], "smooth_steel")
        run.add_mesh(*self.parts["hopper"], "smooth_steel")
        run.add_mesh(*self.parts["plate"], "steel_plate")
        self.L, self.R = self.info["length_m"], p["tube_inner_diameter_mm"] * 0.5e-3
        half_w = self.R * math.sin(math.radians(auger_mesh.OPENING_HALF_ANGLE_DEG))     # hopper half width
        self.plate_z = self.info["plate_z_m"]
        omega = p["rpm"] * 2 * math.pi / 60
        spin = RotationEngine(ids=list(screw), rotationAxis=self.info["conveying_spin_axis"], angularVelocity=omega,
                              rotateAroundZero=True, zeroPoint=(0, 0, 0), label="screw")
        self.spin = spin
        run.start(before_newton=[spin], turning=screw)
        self.slab_lo = np.array([0.0, -half_w, hopper_top - SLAB_M])
        self.slab_hi = np.array([p["intake_length_mm"] * 1e-3, half_w, hopper_top])
        self.per_refill = max(1, int(p["feed_rate_kg_s"] * FEED_S / run.clump_mass))
        self.records = [] if p["keep_pile"] == "stream" else None       # [(t [s], bed.states)] of the stream
        if self.records is not None:
            reach = float(np.max(np.linalg.norm(run.template[:, :3], axis=1) + run.template[:, 3]))
            if p["record_drop_mm"] * 1e-3 < reach:
                print(f"record_drop_mm = {p['record_drop_mm']!r}: must be >= the kernel's reach {reach * 1e3:.2f} mm "
                      "(a recorded kernel is clear of the tube)")
                raise SystemExit(2)
            self.record_z = -self.R - p["record_drop_mm"] * 1e-3        # the stream's record plane
            self.record_lag = math.sqrt(2 * p["record_drop_mm"] * 1e-3 / run.setup["numerics"]["gravity_m_s2"])

    def in_slab(self, pts, r):
        return bool(((pts - r[:, None] > self.slab_lo) & (pts + r[:, None] < self.slab_hi)).all())

    def refill(self, kernels):
        """Insert kernels into the free space of the hopper's top slab."""
        c, r = bed.spheres([i for i in kernels if O.bodies[i].state.pos[2] > self.slab_lo[2] - 0.02])
        return bed.pour(self.scene, self.in_slab, self.slab_lo, self.slab_hi, self.per_refill, existing=(c, r))

    def run(self):
        """Convey until steady with every pile taken (or closed), or time_cap_s: refill, advance,
        count kernels past the outlet, grow and take the piles; then settle a closed pile."""
        p, L, R, plate_z = self.p, self.L, self.R, self.plate_z
        kernels, counted = [], set()
        self.discharged, self.t_series, self.m_series = 0.0, [], []
        self.targets = sorted(p["pile_masses_kg"])
        self.mode = p["keep_pile"]
        self.pile = set()                                           # counted kernels kept for the pile
        self.open = self.mode in PILE_MODES and bool(self.targets)  # kernels counted now join the pile
        recorded = set()
        self.piles, self.n_max = {}, 0
        while O.time < p["time_cap_s"]:
            kernels += self.refill(kernels)
            self.n_max = max(self.n_max, len(kernels))
            self.scene.advance(max(1, int(FEED_S / O.dt)))
            self.scene.check_time("conveying")
            lost, landed, clear = [], [], []
            for i in kernels:
                x, y, z = O.bodies[i].state.pos
                if i not in counted and x > L:
                    counted.add(i)
                    self.discharged += O.bodies[i].state.mass
                    if self.open:
                        self.pile.add(i)
                if self.records is not None and i in counted and i not in recorded and z < self.record_z:
                    clear.append(i)                                 # falling free: past the tube and the push
                    recorded.add(i)
                if z < plate_z - 0.05:
                    lost.append(i)                                  # fell off the plate
                elif i in counted and i not in self.pile and z < -R and (self.records is None or i in recorded):
                    landed.append(i)                                # counted; not part of a pile
            if clear:
                self.records.append((O.time, bed.states(clear)))
            gone = set(lost + landed)
            bed.remove(gone)
            kernels = [i for i in kernels if i not in gone]
            self.pile -= gone
            self.t_series.append(O.time)
            self.m_series.append(self.discharged)
            while self.open and self.discharged >= self.targets[len(self.piles)]:
                if self.mode == "settled" and len(self.piles) == len(self.targets) - 1:
                    self.open = False                               # the last pile: closed, measured at rest
                    break
                self.take_pile(self.pile)
                if len(self.piles) == len(self.targets):
                    self.open, self.pile = False, set()             # every pile taken: no longer needed
            if not self.open and self.done():
                break
        if self.mode == "settled" and not self.open and len(self.piles) < len(self.targets):
            self.settle([i for i in kernels if i not in self.pile])

    def settle(self, others):
        """Stop the screw, remove every kernel but the pile's (`others`), run until AT_REST_SHARE of
        the pile is slower than AT_REST_M_S or for SETTLE_CAP_S, then take the pile."""
        self.spin.angularVelocity = 0.0
        bed.remove(others)
        t0 = O.time
        while True:
            self.scene.advance(max(1, int(FEED_S / O.dt)))
            self.scene.check_time("settling")
            lost = {i for i in self.pile if O.bodies[i].state.pos[2] < self.plate_z - 0.05}
            bed.remove(lost)
            self.pile -= lost
            still = sum(O.bodies[i].state.vel.norm() < AT_REST_M_S for i in self.pile)
            if not self.pile or still >= AT_REST_SHARE * len(self.pile) or O.time - t0 >= SETTLE_CAP_S:
                break
        self.take_pile(self.pile, settled_s=O.time - t0, at_rest_share=still / max(1, len(self.pile)))

    def steady_start(self):
        """Start [s] of the steady part of the 4 Hz mass series (measure.massflow), None before it is steady."""
        t, m = massflow.resample(self.t_series, self.m_series, self.p["sample_hz"])
        return massflow.steady_since(t, m, self.p["steady_window_s"], self.p["steady_tol"])

    def done(self):
        """Steady (and, recording the stream, its window record_s long)?"""
        if self.records is None:
            return self.steady_start() is not None
        start, steady = self.stream_window()
        return steady and O.time - start >= self.p["record_s"] - 1e-9

    def stream_window(self):
        """(start [s], steady) of the stream written: the steady part, else the last record_s; from
        record_lag [s] (a kernel's fall from the outlet to the record plane from rest) after its start, so
        that the kernels of the steady flow have reached the plane."""
        start = self.steady_start()
        if start is None:
            return max(O.time - self.p["record_s"], 0.0), False
        return start + self.record_lag, True

    def take_pile(self, members, **settled):
        """Snapshot and angle of the pile on the plate: those of the kernels `members` at rest and touching,
        not in flight; `settled` (settled_s [s], at_rest_share) is recorded for a pile measured after settling."""
        pile = bed.on_ground([i for i in members if O.bodies[i].state.pos[2] < -self.R])
        name = f"{self.targets[len(self.piles)]:.6g}"
        if not pile:                                        # everything discharged is still in the air
            self.piles[name] = {"t_s": O.time, "aor_deg": None, "n_kernels": 0, "file": None, **settled}
            return
        bed.snapshot(self.scene.out / f"pile_{name}.vtk", pile)
        c, r = bed.spheres(pile)
        fit = angles.pile_angle(c, r, floor=self.plate_z)
        self.piles[name] = {"t_s": O.time, "aor_deg": fit["angle_deg"], "height_m": fit["height_m"],
                            "base_radius_m": fit["base_radius_m"], "n_kernels": len(pile),
                            "mass_kg": sum(O.bodies[i].state.mass for i in pile),
                            "file": f"pile_{name}.vtk", **settled}

    def measure(self):
        """Mass flow at sample_hz (steady part), pile angles, the analytic capacity beside them."""
        p, piles = self.p, self.piles
        flow = massflow.flow_result(np.array(self.t_series), np.array(self.m_series), p,
                                    self.scene.lab["bulk_density_kg_m3"])
        return {
            **flow,
            "pile_aor_deg": {k: v["aor_deg"] for k, v in piles.items()}, "piles": piles,
            "pile_snapshots": {k: v["file"] for k, v in piles.items() if v["file"]},
            "pile_masses_not_reached_kg": self.targets[len(piles):] if self.mode in PILE_MODES else self.targets,
            "n_clumps_max": self.n_max, "swept_volume_per_turn_m3": self.info["swept_volume_per_turn_m3"], "facets": self.info["facets"],
            **(self.write_stream(flow["mass_flow_kg_s"]) if self.records is not None else {})}

    def write_stream(self, flow):
        """stream.npz (physics.stream) of the kernels recorded in the stream window (none written when
        no kernel left the tube in it), with the auger's fitted `flow` [kg/s]; its result keys."""
        start, steady = self.stream_window()
        kept = [(t, s) for t, s in self.records if t > start + 1e-9]
        if not kept:
            return {"stream_file": None, "stream_kernels": 0, "stream_steady": steady}
        cat = {k: np.concatenate([s[k] for _, s in kept]) for k in ("members", "vel", "angvel", "ori", "mass")}
        times = np.repeat([t - start for t, _ in kept], [len(s["mass"]) for _, s in kept])
        duration = O.time - start
        stream.save(self.scene.out / names.STREAM_NPZ, times, cat["members"], cat["vel"], cat["angvel"], cat["ori"],
                    self.scene.template, self.p["shape"], cat["mass"].mean(), duration, self.plate_z, flow, self.p)
        return {"stream_file": names.STREAM_NPZ, "stream_kernels": int(len(times)), "stream_duration_s": float(duration),
                "stream_flow_kg_s": float(cat["mass"].sum() / duration), "stream_steady": steady}

    def save(self, result):
        """Rig VTK files, result.json (pile snapshots were written as they were taken)."""
        for name, mesh in self.parts.items():
            export.write_mesh(self.scene.out / f"geometry_{name}.vtk", *mesh)
        return super().save(result)


if __name__ == "__main__":
    scene.main(Auger)
