"""Run under YADE by test_contact_physics: the rolling moment at a turning wall, per
[numerics] wall_spin. Two plates, each with a 1-sphere kernel held still in position
(blocked) pressed into it: plate "turning" spins at W about a horizontal axis through the
contact point while its kernel does not spin; plate "static" stands while its kernel spins
at W about the same axis. After N steps, prints JSON: the bending moment of each contact [N m]
and the rolling stiffness kr [N m/rad]."""
import json

from yade import O, RotationEngine

from geometry import meshes
from yade_scripts import scene

W, N, OVERLAP = 2.0, 20, 2e-5            # [rad/s], steps, [m]
RUN = scene.Run()
RUN.setup_contacts()
R = float(RUN.template[0, 3])
kernels, walls = {}, {}
for name, y in (("turning", 0.0), ("static", 1.0)):
    walls[name] = RUN.add_mesh(*meshes.plate((0.3, y, 0), 0.4), "acrylic")
    kernels[name] = RUN.add_clump((0.25, y + 0.03, R - OVERLAP))
    O.bodies[kernels[name]].state.blockedDOFs = "xyzXYZ"
O.bodies[kernels["static"]].state.angVel = (W, 0, 0)
turn = RotationEngine(ids=walls["turning"], rotationAxis=(1, 0, 0), angularVelocity=W, rotateAroundZero=True,
                      zeroPoint=(0, 0.03, 0))
RUN.start(before_newton=[turn], turning=walls["turning"])
RUN.advance(N)
out = {}
for name, k in kernels.items():
    i = O.interactions[walls[name][0], k]
    out[name] = list(i.phys.momentBend)
print("JSON" + json.dumps({"moment_n_m": out, "kr_n_m_per_rad": RUN.derived["krot_n_m_per_rad"],
                           "dt_s": O.dt, "steps": N, "spin_rad_s": W, "wall_spin": RUN.derived["wall_spin"],
                           "engines": [type(e).__name__ for e in O.engines]}))
