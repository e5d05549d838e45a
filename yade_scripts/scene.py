"""What every rig shares: the run's params.json, the contact set-up, clump and wall
insertion, clocks, result.json, and the Rig interface.

The parent (runs.launch) writes the run folder's params.json before YADE starts;
the yade-batch table row names only the folder (`out`). The child reads nothing
else: not config/study.toml. A rig script is a Rig subclass and a short main::

    class Bucket(scene.Rig):
        def build(self): ...        # walls (add_mesh), kernels (add_clump), engines (start)
        def run(self): ...          # the test itself, in chunks of steps (advance, check_time)
        def measure(self): ...      # -> result dict (numpy measurement in postproc)
        def save(self, result): ... # files beside result.json, then super().save(result)

    if __name__ == "__main__":
        scene.main(Bucket)
"""
import time
from pathlib import Path

import numpy as np
from yade import (Bo1_Facet_Aabb, Bo1_Sphere_Aabb, ForceResetter, InsertionSortCollider, NewtonIntegrator, O,
                  PyRunner, Quaternion, Vector3, utils)

from core import names
from core.jsonio import has_nan, read_json, write_json
from core.versions import CHILD_PACKAGES, versions
from physics import clumps, elastic
from yade_scripts import contact

EXIT_TIMEOUT = 124
EXIT_NAN = 3
BEAT_S = 5.0                  # [s] of wall time between heartbeats (runs.watch ends a run whose beat is too old)


def run_folder():
    """The run folder named by the yade-batch table row (`out`), else the working directory."""
    utils.readParamsFromTable(noTableOk=True, unknownOk=True, out=".")
    from yade.params import table
    return Path(table.out).resolve()


class Run:
    """One simulation: its parameters (params.json), its folder and its clocks."""

    def __init__(self, out=None, doc=None):
        """out: the run folder (default: the table row's); doc: its run document, default
        <out>/params.json (an exported material, ./study export --format yade, passes its own)."""
        self.cpu0, self.wall0 = time.process_time(), time.time()
        self.out = Path(out).resolve() if out else run_folder()
        doc = doc or read_json(self.out / names.PARAMS)
        self.rig, self.p, self.setup, self.lab = doc["rig"], doc["params"], doc["setup"], doc["lab"]
        self.token, self.timeout_s, self.scale = doc["run_token"], doc["timeout_s"], doc["scale"]
        self.rng = np.random.default_rng(self.p["seed"])
        self.template = self.clump(self.p["shape"])
        self.derived, self.mat, self.surfaces = {}, {}, {}
        self.walls = None
        self._next_beat = 0.0
        self.beat()

    def beat(self):
        """Touch the run folder's heartbeat file when BEAT_S of wall time have passed since the last
        touch (an mtime update needs no free disk space; a deleted run folder ends the run)."""
        now = time.monotonic()
        if now >= self._next_beat:
            (self.out / names.HEARTBEAT).touch()
            self._next_beat = now + BEAT_S

    def clump(self, shape):
        """(n, 4) sphere centres and radii [m] of clump template `shape` (one named in params.json)."""
        return np.asarray(self.setup["clumps_mm"][str(shape)], dtype=float) * 1e-3

    # ------------------------------------------------------------ set-up
    def rolling_model(self):
        """[numerics] rolling_model of the run (absent from params.json at its default)."""
        return self.setup["numerics"].get("rolling_model", names.DEFAULT_ROLLING)

    def wall_spin(self):
        """[numerics] wall_spin of the run (absent from params.json at its default)."""
        return self.setup["numerics"].get("wall_spin", names.DEFAULT_WALL_SPIN)

    def setup_contacts(self, extra_radii=()):
        """Materials, fixed time step and rolling stiffness from the kernel template.

        dt = dt_rayleigh_fraction x Rayleigh time of the smallest sphere in the
        scene; krot from the smallest principal inertia of the clump.
        """
        corn = self.setup["materials"]["corn"]
        for name, mat in contact.materials(self.setup["materials"], self.p).items():
            self.mat[name] = O.materials.append(mat)
        rmin = min([self.template[:, 3].min(), *extra_radii])
        t_r = elastic.rayleigh_time(rmin, self.p["density_kg_m3"], corn["shear_modulus_pa"], corn["poisson"])
        O.dt = self.p["dt_rayleigh_fraction"] * t_r
        mp = clumps.mass_properties(self.template, self.p["density_kg_m3"], cell=self.template[:, 3].min() / 25)
        self.clump_mass = mp["mass_kg"]
        krot = elastic.rolling_stiffness(self.setup["numerics"]["rolling_stiffness_factor"],
                                         mp["principal_inertia_kg_m2"][0], O.dt)
        self.derived.update(dt_s=O.dt, rayleigh_time_s=t_r, min_radius_m=rmin, krot_n_m_per_rad=krot,
                            clump_mass_kg=mp["mass_kg"], clump_volume_m3=mp["volume_m3"],
                            clump_principal_inertia_kg_m2=mp["principal_inertia_kg_m2"])

    def add_mesh(self, points, triangles, surface, **kw):
        """Append a triangle mesh (points [m], index triples) as fixed facets of `surface`."""
        ids = O.bodies.append([utils.facet([tuple(points[j]) for j in tri], material=self.mat[surface],
                                           fixed=True, **kw) for tri in triangles])
        self.surfaces.setdefault(surface, []).extend(ids)
        return ids

    def add_clump(self, pos, ori=None, template=None):
        """Append one kernel of the template (default: the run's) at centre `pos` [m] with orientation `ori`."""
        tpl = self.template if template is None else template
        ori = Quaternion((1, 0, 0), 0) if ori is None else ori
        c = Vector3(*pos)
        return self.add_kernel([(c + ori * Vector3(x, y, z), r) for x, y, z, r in tpl])

    def add_kernel(self, members):
        """Append one kernel made of `members` [(centre [m], radius [m])], clumped if more than one;
        member masses are set to the clump mass so that contact damping uses the
        particle's mass (as EDEM does) and restitution comes out as set."""
        spheres = [utils.sphere(tuple(c), float(r), material=self.mat["corn"]) for c, r in members]
        if len(spheres) == 1:
            return O.bodies.append(spheres[0])
        cid, members = O.bodies.appendClumped(spheres, discretization=self.setup["numerics"]["clump_discretization"])
        m = O.bodies[cid].state.mass
        for i in members:
            O.bodies[i].state.mass = m
        return cid

    def start(self, before_newton=(), after_newton=(), turning=()):
        """Install the engine chain.

        Corn-wall rolling friction is native for the first wall surface added;
        surfaces with another mu_r get the per-step WallRolling hook. `turning`: ids
        of the walls an engine turns (the auger's screw), for [numerics] wall_spin.
        """
        import __main__
        krot = self.derived["krot_n_m_per_rad"]
        mu = {s: self.p[f"{names.SURFACE_PAIR[s]}_roll"] for s in self.surfaces}
        native = next(iter(mu.values()), 0.0)
        model = self.rolling_model()
        edem = model == "edem_standard"
        self.walls = contact.WallRolling(krot, contact.com_lever if edem else contact.sphere_lever)
        for s, ids in self.surfaces.items():
            if mu[s] != native:
                self.walls.add(ids, mu[s])
        hook = [PyRunner(command="STUDY_WALLS.apply()", iterPeriod=1, label="wall_rolling")] if self.walls.walls else []
        __main__.STUDY_WALLS = self.walls
        if edem:
            __main__.STUDY_LEVER = contact.ComLever(self.p["cc_roll"], native, self.walls)
            hook.insert(0, PyRunner(command="STUDY_LEVER.apply()", iterPeriod=contact.LEVER_PERIOD, label="com_lever"))
        spin = self.wall_spin()
        if spin == "own" and turning:
            __main__.STUDY_SPIN = contact.OwnSpin(turning)
            hook.append(PyRunner(command="STUDY_SPIN.apply()", iterPeriod=1, label="own_spin"))
        g = self.setup["numerics"]["gravity_m_s2"]
        O.engines = ([ForceResetter(),
                      InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()], label="collider"),
                      contact.interaction_loop(self.p, self.mat, krot, native)]
                     + list(before_newton)
                     + [NewtonIntegrator(gravity=(0, 0, -g), damping=0.0, label="newton")]
                     + hook + list(after_newton))
        self.derived.update(wall_mu_r_native=native, wall_mu_r_hooked={s: m for s, m in mu.items() if m != native},
                            rolling_model=model, wall_spin=spin)

    # ------------------------------------------------------------ running
    def advance(self, steps):
        """Run `steps` time steps in this thread (O.run(n, True) idles ~40 ms per call), with heartbeats."""
        for _ in range(int(steps)):
            O.step()
            self.beat()

    def check_time(self, phase=""):
        """Abort with exit code 124 when the run exceeds its wall-time limit (core.params.wall_limit);
        print a progress line to the log at most every 30 s."""
        self.beat()
        now = time.time()
        if now - getattr(self, "_shown", self.wall0) > 30.0:
            self._shown = now
            print(f"[{self.rig}] {phase} simulated {O.time:.3f} s, step {O.iter}, {len(O.bodies)} bodies, "
                  f"wall {now - self.wall0:.0f} s", flush=True)
        if self.timeout_s is not None and now - self.wall0 > self.timeout_s:
            print(f"TIMEOUT after {time.time() - self.wall0:.0f} s (runner.run_timeout_s = {self.timeout_s})")
            raise SystemExit(EXIT_TIMEOUT)

    def finish(self, result):
        """result.json (atomic) with clocks, derived values, versions and the run token added;
        exit code 3 if any value is NaN."""
        result = dict(result, sim_time_s=O.time, steps=O.iter, threads=O.numThreads,
                      cpu_s=time.process_time() - self.cpu0, wall_s=time.time() - self.wall0, scale=self.scale, profile=self.p["profile"],
                      shape=self.p["shape"], derived=self.derived, versions=versions(CHILD_PACKAGES), run_token=self.token)
        if has_nan(result):
            write_json(self.out / names.RESULT_NAN, result)
            print("NaN in result: written to result.nan.json, run counts as failed")
            raise SystemExit(EXIT_NAN)
        write_json(self.out / names.RESULT, result)
        print("RESULT", {k: v for k, v in result.items() if not isinstance(v, (list, dict))})
        return result


class Rig:
    """A test rig in the scene (subclasses: one per yade_scripts/<rig>.py)."""

    def __init__(self, run):
        self.scene, self.p = run, run.p

    def build(self):
        """Walls, kernels and engines."""
        raise NotImplementedError

    def run(self):
        """The test: advance the scene until it is done."""
        raise NotImplementedError

    def measure(self):
        """The result of the test as a dict (result.json keys)."""
        raise NotImplementedError

    def save(self, result):
        """result.json (files beside it are written by the subclass first)."""
        return self.scene.finish(result)


def main(rig_class, out=None):
    """Build, run, measure and save one rig from its run folder's params.json."""
    run = Run(out)
    rig = rig_class(run)
    rig.build()
    run.beat()
    rig.run()
    run.beat()
    result = rig.measure()
    run.beat()
    return rig.save(result)
