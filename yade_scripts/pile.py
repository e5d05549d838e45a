"""Pile rig (Table 4): the auger's recorded outlet stream replayed onto the steel plate, without
tube, screw or hopper, so that a pile's cost does not carry the auger's.

Input: stream_file, the stream.npz of an auger run with keep_pile = "stream" (physics.stream: each
kernel in its state when first seen below the record plane under the outlet, over the steady flow).
The plate lies plate_drop_mm under the outlet's lower edge (the auger's plate_drop_mm above its own
plate), centred under it. Every FEED_S the kernels whose replay time has
come (physics.stream.REPLAY_RULE: the record cycled, each pass turned about the vertical and each
kernel jittered) are inserted in their recorded state, carried ballistically from their replay time
to the insertion (less than FEED_S); one whose spheres would overlap a sphere already there
(physics.stream.overlapping) waits for the next insertion where it was due, held in that state, up to
MAX_WAITS times, then is dropped (counted). Held, not carried on: a waiting kernel carried on in free
flight falls into the growing pile, keeps overlapping it, and finds room only below the plate, where
it is inserted and lost (measured at full size: every kernel lost below the plate was inserted there).

Measured: the mass on the plate against time (a kernel counts once it has landed: touching
something and slower than bed.IN_FLIGHT_M_S; it stops counting if it falls off the plate), read at
sample_hz, its steady rate (measure.massflow, the auger's rule) beside the record's rate. One pour
gives all masses: the pile is measured at each mass of pile_masses_kg on the plate as it is poured,
the flow still on, as the lab did ("estimated at four corn masses ... as discharged onto the
stainless-steel surface", high-speed camera images of the pouring); the kernels then on the plate
and not in flight are the pile, its angle measure.angles.pile_silhouette (the side camera's
silhouette) beside pile_angle (the ring profile); the pour ends at the last mass (or time_cap_s).

Checkpoints and frozen core: yade_scripts/pile_state.py (a killed run resumes from checkpoint.npz). Besides
every checkpoint_s of wall time and each measured mass, `kill -USR1 <pid>` asks for one at the next insertion
(e.g. before a session that must end stops the run: doe.keeper then keeps it in the repository).
Where the time goes: result.json time_split, the wall time of each YADE engine and of the rig's Python parts
(insert, count, freeze, piles) since the start or the resume (YADE's engine timers are wall clocks), and
time_split_total_s, the same over the whole pour (kept in each checkpoint, printed with it in the log).

Run: ./study run-one pile --profile paper --set stream_file=DIR/stream.npz --set "pile_masses_kg=[10, 20]" --out DIR2
"""
import hashlib
import signal
import time
from pathlib import Path

import numpy as np
from yade import O

from core import names
from geometry import export, meshes
from geometry.auger import FEED_S
from physics import stream
from measure import angles, massflow
from yade_scripts import bed, pile_state, scene

MAX_WAITS = 10               # insertions a kernel may wait for room before it is dropped
CHECKPOINT_SIGNAL = signal.SIGUSR1      # a checkpoint at the next insertion, the run going on
FREEZE_EVERY = 5             # [insertions] between frozen-core passes


class Pile(scene.Rig):
    """The steel plate and the replayed stream."""

    def build(self):
        run, p = self.scene, self.p
        path = Path(p["stream_file"])
        try:
            self.rec = stream.load(path)
        except ValueError as e:
            print(f"stream_file: {e}")
            raise SystemExit(2)
        run.setup_contacts()
        bad = stream.mismatch(self.rec, run.template, p["density_kg_m3"])
        if bad:
            print(f"stream_file {path}: " + ", ".join(f"{k} = {a!r} where this run has {b!r}" for k, a, b in bad))
            raise SystemExit(2)
        self.fingerprint = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
        outlet_z = self.rec["plate_z_m"] + self.rec["params"]["plate_drop_mm"] * 1e-3    # the outlet's lower edge
        self.plate_z = outlet_z - p["plate_drop_mm"] * 1e-3
        lowest = float((self.rec["members"][:, :, 2] - run.template[:, 3]).min())
        if lowest <= self.plate_z:
            print(f"plate_drop_mm = {p['plate_drop_mm']!r}: the plate must lie below the recorded stream, whose lowest "
                  f"sphere is {(outlet_z - lowest) * 1e3:.1f} mm under the outlet")
            raise SystemExit(2)
        x0 = self.rec["params"].get("length_mm", 0.0) * 1e-3            # the auger's outlet, as in its rig
        self.plate = meshes.plate((x0, 0.0, self.plate_z), p["plate_size_mm"] * 1e-3)
        run.add_mesh(*self.plate, "steel_plate")
        run.start()
        self.radii = run.template[:, 3]
        self.kernel_len = float(np.ptp(run.template[:, 2] + [[-1], [1]] * self.radii))   # along the template's axis
        self.g = run.setup["numerics"]["gravity_m_s2"]
        self.core = pile_state.Core(self.kernel_len, p) if p["freeze"] else None
        self.s = pile_state.fresh()
        self.kernels = []
        self.resumed_from = pile_state.resume(self, self.scene.out / names.CHECKPOINT_NPZ)
        O.timingEnabled = True                  # where the steps go: each engine's time (time_split)
        self.python_s = {"insert": 0.0, "count": 0.0, "freeze": 0.0, "piles": 0.0}

    # ------------------------------------------------------------ the stream
    def due(self, t):
        """Kernels of the replay whose time has come by rig time `t` [s] (after those waiting):
        [(members, vel, angvel, since [s], waits)]."""
        s = self.s
        out = list(s["waiting"])
        while True:
            if s["pass_k"] != getattr(self, "_pass_k", None):
                self._pass = stream.replay_pass(self.rec, s["pass_k"], self.p["seed"], self.p["replay_turn_deg"],
                                                self.p["replay_jitter_mm"] * 1e-3)
                self._pass_k = s["pass_k"]
            ts = self._pass["t_s"]
            while s["cursor"] < len(ts) and ts[s["cursor"]] <= t + 1e-9:
                i = s["cursor"]
                out.append((self._pass["members"][i], self._pass["vel"][i], self._pass["angvel"][i], ts[i], 0))
                s["cursor"] += 1
            if s["cursor"] < len(ts):
                return out
            s["pass_k"], s["cursor"] = s["pass_k"] + 1, 0

    def insert(self, t):
        """Insert the due kernels that find room; the others wait (or are dropped after MAX_WAITS)."""
        s, due = self.s, self.due(t)
        s["waiting"] = []
        if not due:
            return
        lo = np.min([m.min(axis=0) for m, *_ in due], axis=0) - 2 * self.kernel_len
        hi = np.max([m.max(axis=0) for m, *_ in due], axis=0) + 2 * self.kernel_len
        c, r = bed.spheres(self.kernels) if self.kernels else (np.zeros((0, 3)), np.zeros(0))
        near = np.all((c > lo) & (c < hi), axis=1)
        c, r = c[near], r[near]
        for members, vel, angvel, since, waits in due:
            if not waits:                                   # a waiting kernel is held where it was due
                members, vel = stream.ballistic(members, self.radii, vel, angvel, t - since, self.g)
            if stream.overlapping(members, self.radii, c, r):
                if waits < MAX_WAITS:
                    s["waiting"].append((members, vel, angvel, t, waits + 1))
                    s["waited"] += 1
                else:
                    s["dropped"] += 1
                continue
            i = bed.add_moving(self.scene, members, self.radii, vel, angvel)
            self.kernels.append(i)
            s["flying"].add(i)
            s["inserted_kg"] += O.bodies[i].state.mass
            c, r = np.vstack([c, members]), np.concatenate([r, self.radii])

    # ------------------------------------------------------------ the pour
    def run(self):
        """Insert, advance FEED_S, count the landed mass, measure each pile mass, checkpoint, freeze."""
        p, s = self.p, self.s
        targets = sorted(p["pile_masses_kg"])
        wall_mark, asked, start_kg = time.time(), [], s["on_plate_kg"]
        signal.signal(CHECKPOINT_SIGNAL, lambda *_: asked.append(True))
        while s["t"] < p["time_cap_s"] and len(s["piles"]) < len(targets):
            self.timed("insert", self.insert, s["t"])
            self.scene.advance(max(1, int(round(FEED_S / O.dt))))
            s["t"] = s["t0"] + O.time
            self.scene.check_time(self.progress(start_kg, targets))
            self.timed("count", self.count)
            s["ticks"] += 1
            if self.core is not None and s["ticks"] % FREEZE_EVERY == 0:
                s["frozen"] |= self.timed("freeze", self.core.freeze, self.kernels, s["landed"], s["frozen"])
                s["frozen_max"] = max(s["frozen_max"], len(s["frozen"]))
            while len(s["piles"]) < len(targets) and s["on_plate_kg"] >= targets[len(s["piles"])]:
                self.timed("piles", self.take_pile, targets[len(s["piles"])])   # and a checkpoint: the tick's end state
                wall_mark = time.time()
            if asked or time.time() - wall_mark >= p["checkpoint_s"]:
                pile_state.write(self, self.scene.out / names.CHECKPOINT_NPZ)
                print(f"[pile] checkpoint at {s['t']:.3f} s{' (asked by a signal)' * bool(asked)}; the pour's wall "
                      f"time so far: {self.split_text()}", flush=True)
                wall_mark, asked[:] = time.time(), []

    def progress(self, start_kg, targets):
        """The pour's progress for the log: mass on the plate, and the wall time to the next measured mass and to
        the last by this process's wall time since it started: a step costs in proportion to the kernels on the
        plate, which grow with the mass m poured at a steady rate, so the cost to m grows as m ** 2 (measured at
        full size: CPU ~ 205 m ** 2 CPU s per kg ** 2 from 3.0 to 4.4 kg, docs/validation.md)."""
        on, wall = self.s["on_plate_kg"], time.time() - self.scene.wall0
        head = f"pouring, {on:.2f} of {targets[-1]:g} kg on the plate"
        if on <= start_kg:
            return head + ";"
        left = lambda m: (m ** 2 - on ** 2) * wall / (on ** 2 - start_kg ** 2)       # [s of wall] to m kg
        when = lambda m: f"{left(m) / 3600:.1f} h" if left(m) >= 3600 else f"{left(m) / 60:.0f} min"
        ahead = [m for m in targets if m > on][:1] + [targets[-1]]
        return head + ", wall " + ", ".join(f"{when(m)} to {m:g} kg" for m in dict.fromkeys(ahead)) \
            + " (the cost grows as the mass squared);"

    def cpu_s_total(self):
        """CPU time of the pour so far [s], the processes before a resume included."""
        return self.s["cpu_before_s"] + time.process_time() - self.scene.cpu0

    def timed(self, part, fn, *args):
        """fn(*args), its wall time [s] added to the rig's Python time of `part` (time_split)."""
        t0 = time.perf_counter()
        out = fn(*args)
        self.python_s[part] += time.perf_counter() - t0
        return out

    def time_split(self):
        """Where this process's wall time went [s]: each YADE engine's (O.timingEnabled, a wall clock; the
        InteractionLoop's, "contacts", holds the contact laws) and the rig's Python parts, since the start or resume."""
        engines: dict[str, float] = {}
        for e in O.engines:
            key = e.label or type(e).__name__
            engines[key] = engines.get(key, 0.0) + e.execTime * 1e-9
        return {"engines_wall_s": engines, "python_wall_s": dict(self.python_s),
                "wall_s": time.time() - self.scene.wall0}

    def split_total_s(self):
        """Where the pour's wall time went so far [s], the processes before a resume included: time_split's
        parts in one dict (the Python ones as "python <part>")."""
        split = self.time_split()
        now = {**split["engines_wall_s"], **{f"python {k}": v for k, v in split["python_wall_s"].items()}}
        before = self.s["split_before_s"]
        return {k: before.get(k, 0.0) + now.get(k, 0.0) for k in {*before, *now}}

    def split_text(self):
        """split_total_s as shares for the log, largest first."""
        split = self.split_total_s()
        total = sum(split.values()) or 1.0
        return ", ".join(f"{k} {v / total:.0%}" for k, v in sorted(split.items(), key=lambda kv: -kv[1]) if v > 0)

    def count(self):
        """Land the kernels in flight that came to rest on something; drop those off the plate."""
        s = self.s
        lost = {i for i in self.kernels if O.bodies[i].state.pos[2] < self.plate_z - 0.05}
        for i in lost & s["landed"]:
            s["on_plate_kg"] -= O.bodies[i].state.mass
        s["lost_kg"] += bed.remove(lost)
        for i in bed.on_ground([i for i in s["flying"] if i not in lost]):
            s["flying"].discard(i)
            s["landed"].add(i)
            s["on_plate_kg"] += O.bodies[i].state.mass
        self.kernels = [i for i in self.kernels if i not in lost]
        s["flying"] -= lost
        s["landed"] -= lost
        s["frozen"] -= lost
        s["series"].append([s["t"], s["inserted_kg"], s["on_plate_kg"]])

    def take_pile(self, mass):
        """Snapshot, silhouette and ring angles of the pile on the plate at `mass` [kg], then a checkpoint."""
        s, name = self.s, f"{mass:.6g}"
        pile = sorted(s["frozen"]) + bed.on_ground(sorted(s["landed"] - s["frozen"]))   # frozen: at rest, buried
        c, r = bed.spheres(pile)
        cam = angles.pile_silhouette(c, r, floor=self.plate_z, kernel_len=self.kernel_len)
        ring = angles.pile_angle(c, r, floor=self.plate_z)
        bed.snapshot(self.scene.out / f"pile_{name}.vtk", pile)
        s["piles"][name] = {"t_s": s["t"], "aor_deg": cam["mean_deg"], "angles_deg": cam["angles_deg"],
                            "heap": cam["heap"], "heap_sides": cam["heap_sides"], "drop_kernels": cam["drop_kernels"],
                            "fit_methods": cam["methods"], "height_m": cam["height_m"], "apex_xy_m": cam["apex_xy"],
                            "ring_aor_deg": ring["angle_deg"], "base_radius_m": ring["base_radius_m"],
                            "n_kernels": len(pile), "mass_kg": float(sum(O.bodies[i].state.mass for i in pile)),
                            "on_plate_kg": s["on_plate_kg"], "inserted_kg": s["inserted_kg"],
                            "n_frozen": len(s["frozen"]), "cpu_s_total": self.cpu_s_total(), "file": f"pile_{name}.vtk",
                            "checkpoint": f"checkpoint_{name}kg.npz"}
        pile_state.write(self, self.scene.out / names.CHECKPOINT_NPZ, copy=self.scene.out / f"checkpoint_{name}kg.npz")

    def measure(self):
        """Mass on the plate against time and its steady rate beside the record's; the piles."""
        p, s, rec = self.p, self.s, self.rec
        t, inserted, on_plate = (np.array(col) for col in zip(*s["series"]))
        ts, ms, fit = massflow.scale_fit(t, on_plate, p)
        target = stream.rate(rec)
        targets = sorted(p["pile_masses_kg"])
        return {"mass_flow_kg_s": fit["rate_kg_s"], "mass_flow_r2": fit["r2"], "fit_window_s": fit["window_s"],
                "fit_method": fit["method"], "stream_flow_kg_s": target, "flow_ratio": fit["rate_kg_s"] / target,
                "auger_flow_kg_s": rec["auger_flow_kg_s"], "stream_rpm": rec["params"].get("rpm"),
                "mass_series": [[float(a), float(b)] for a, b in zip(ts, ms)],
                "inserted_series": [[float(a), float(b)] for a, b in zip(t, inserted)],
                "pile_aor_deg": {k: v["aor_deg"] for k, v in s["piles"].items()}, "piles": s["piles"],
                "pile_masses_not_reached_kg": targets[len(s["piles"]):], "measured": "as poured",
                "replay_rule": stream.REPLAY_RULE.format(turn=p["replay_turn_deg"], jitter=p["replay_jitter_mm"],
                                                         tol=stream.OVERLAP_TOL),
                "passes": s["pass_k"] + 1, "kernels_waited": s["waited"], "kernels_dropped": s["dropped"],
                "inserted_kg": s["inserted_kg"], "on_plate_kg": s["on_plate_kg"], "lost_kg": s["lost_kg"],
                "pour_time_s": s["t"], "n_clumps": len(self.kernels), "n_frozen_max": s["frozen_max"],
                "resumed_from_s": self.resumed_from, "cpu_s_total": self.cpu_s_total(),
                "time_split": self.time_split(), "time_split_total_s": self.split_total_s(),
                "stream_fingerprint": self.fingerprint}

    def save(self, result):
        """The plate's VTK file, result.json (pile snapshots and checkpoints were written as they were taken)."""
        export.write_mesh(self.scene.out / "geometry_plate.vtk", *self.plate)
        return super().save(result)


if __name__ == "__main__":
    scene.main(Pile)
