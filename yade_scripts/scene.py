"""What every rig script shares: parameters from the yade-batch table, the
contact set-up, clump and wall insertion, clocks and the run folder.

A rig script does::

    RUN = scene.Run("bucket")          # reads the table row, resolves the config
    RUN.setup_contacts()               # materials, dt, rolling stiffness
    ... build walls with RUN.add_mesh(...), clumps with RUN.add_clump(...)
    RUN.start(extra_engines)           # engines; writes params.json
    ... RUN.advance(n) in chunks, RUN.check_time()
    RUN.finish({...})                  # writes result.json
"""
import time
from pathlib import Path

import numpy as np
from yade import (Bo1_Facet_Aabb, Bo1_Sphere_Aabb, ForceResetter, InsertionSortCollider, NewtonIntegrator, O,
                  PyRunner, Quaternion, Vector3, utils)

from studylib import config, runio
from studylib import params as P
from yade_scripts import clumps, contact, elastic

EXIT_TIMEOUT = 124
EXIT_NAN = 3


class Run:
    """One simulation: its parameters, its folder and its clocks."""

    def __init__(self, rig):
        self.cpu0, self.wall0 = time.process_time(), time.time()
        self.rig, self.cfg = rig, config.load()
        keys = list(P.spec(rig)) + list(P.NOT_COMPARED)
        utils.readParamsFromTable(noTableOk=True, **{k: None for k in keys})
        from yade.params import table
        explicit = {k: getattr(table, k) for k in keys if getattr(table, k) is not None}
        self.out = Path(explicit.pop("out", ".")).resolve()
        self.out.mkdir(parents=True, exist_ok=True)
        self.explicit = explicit
        self.p = P.resolve(self.cfg, rig, explicit)
        self.rng = np.random.default_rng(self.p["seed"])
        self.template = clumps.template(self.cfg, self.p["shape"])
        self.derived, self.mat, self.surfaces = {}, {}, {}
        self.walls = None
        self.timeout_s = self.cfg["runner"]["run_timeout_s"]

    # ------------------------------------------------------------ set-up
    def setup_contacts(self, extra_radii=()):
        """Materials, fixed time step and rolling stiffness from the kernel template.

        dt = dt_rayleigh_fraction x Rayleigh time of the smallest sphere in the
        scene; krot from the smallest principal inertia of the clump.
        """
        corn = self.cfg["materials"]["corn"]
        for name, mat in contact.materials(self.cfg, self.p).items():
            self.mat[name] = O.materials.append(mat)
        rmin = min([self.template[:, 3].min(), *extra_radii])
        t_r = elastic.rayleigh_time(rmin, self.p["density_kg_m3"], corn["shear_modulus_pa"], corn["poisson"])
        O.dt = self.p["dt_rayleigh_fraction"] * t_r
        mp = clumps.mass_properties(self.template, self.p["density_kg_m3"], cell=self.template[:, 3].min() / 25)
        self.clump_mass = mp["mass_kg"]
        krot = elastic.rolling_stiffness(self.cfg["numerics"]["rolling_stiffness_factor"],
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
        cid, members = O.bodies.appendClumped(spheres, discretization=self.cfg["numerics"]["clump_discretization"])
        m = O.bodies[cid].state.mass
        for i in members:
            O.bodies[i].state.mass = m
        return cid

    def start(self, before_newton=(), after_newton=()):
        """Install the engine chain and write params.json.

        Corn-wall rolling friction is native for the first wall surface added;
        surfaces with another mu_r get the per-step WallRolling hook.
        """
        import __main__
        krot = self.derived["krot_n_m_per_rad"]
        mu = {s: self.p[f"{contact.SURFACES[s]}_roll"] for s in self.surfaces}
        native = next(iter(mu.values()), 0.0)
        self.walls = contact.WallRolling(krot)
        for s, ids in self.surfaces.items():
            if mu[s] != native:
                self.walls.add(ids, mu[s])
        hook = [PyRunner(command="STUDY_WALLS.apply()", iterPeriod=1, label="wall_rolling")] if self.walls.walls else []
        __main__.STUDY_WALLS = self.walls
        g = self.cfg["numerics"]["gravity_m_s2"]
        O.engines = ([ForceResetter(),
                      InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()], label="collider"),
                      contact.interaction_loop(self.p, self.mat, krot, native)]
                     + list(before_newton)
                     + [NewtonIntegrator(gravity=(0, 0, -g), damping=0.0, label="newton")]
                     + hook + list(after_newton))
        self.derived.update(wall_mu_r_native=native, wall_mu_r_hooked={s: m for s, m in mu.items() if m != native})
        self.write_params()

    def write_params(self):
        """params.json: every parameter used, what was derived from them, versions."""
        runio.write_json(self.out / "params.json", {
            "rig": self.rig, "run_id": self.out.name, "params": self.p, "explicit": self.explicit,
            "derived": self.derived, "scale": self.scale(), "config_hash": self.cfg["_hash"],
            "physics_hash": config.physics_hash(self.cfg, self.p["profile"], self.rig),
            "versions": runio.versions()})

    def scale(self):
        """Profile overrides of the full-size rig: {key: [paper, used]}."""
        if self.rig not in ("bucket", "anchor", "auger"):
            return {}
        return config.scale_notes(self.cfg, self.rig, self.p["profile"])

    # ------------------------------------------------------------ running
    @staticmethod
    def advance(steps):
        """Run `steps` time steps in this thread (O.run(n, True) idles ~40 ms per call)."""
        for _ in range(int(steps)):
            O.step()

    def check_time(self, phase=""):
        """Abort with exit code 124 when the run exceeds runner.run_timeout_s of wall time;
        print a progress line to the log at most every 30 s."""
        now = time.time()
        if now - getattr(self, "_shown", self.wall0) > 30.0:
            self._shown = now
            print(f"[{self.rig}] {phase} simulated {O.time:.3f} s, step {O.iter}, {len(O.bodies)} bodies, "
                  f"wall {now - self.wall0:.0f} s", flush=True)
        if now - self.wall0 > self.timeout_s:
            print(f"TIMEOUT after {time.time() - self.wall0:.0f} s (runner.run_timeout_s = {self.timeout_s})")
            raise SystemExit(EXIT_TIMEOUT)

    def finish(self, result):
        """result.json (atomic) with clocks added; exit code 3 if any value is NaN."""
        result = dict(result, sim_time_s=O.time, steps=O.iter, cpu_s=time.process_time() - self.cpu0,
                      wall_s=time.time() - self.wall0, scale=self.scale(), profile=self.p["profile"],
                      shape=self.p["shape"])
        if runio.has_nan(result):
            runio.write_json(self.out / "result.nan.json", result)
            print("NaN in result: written to result.nan.json, run counts as failed")
            raise SystemExit(EXIT_NAN)
        runio.write_json(self.out / "result.json", result)
        print("RESULT", {k: v for k, v in result.items() if not isinstance(v, (list, dict))})
        return result
