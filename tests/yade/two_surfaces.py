"""Run under YADE by test_contact_physics: two plates of different rolling
friction in one scene (acrylic first: native; steel plate: the per-step
WallRolling hook) with a 1-sphere kernel rolling on each. Prints JSON."""
import json

from yade import O

from geometry import meshes
from yade_scripts import scene

RUN = scene.Run()
RUN.setup_contacts()
R = float(RUN.template[0, 3])
RUN.add_mesh(*meshes.plate((0.3, 0.0, 0), 0.4), "acrylic")
RUN.add_mesh(*meshes.plate((0.3, 1.0, 0), 0.4), "steel_plate")
balls = {s: RUN.add_clump((0, y, R)) for s, y in (("acrylic", 0.0), ("steel_plate", 1.0))}
RUN.start()
RUN.advance(int(0.1 / O.dt))
v0 = 0.3
for b in balls.values():
    O.bodies[b].state.vel, O.bodies[b].state.angVel = (v0, 0, 0), (0, v0 / R, 0)
t0 = O.time
RUN.advance(int(0.2 / O.dt))
out = {s: (v0 - O.bodies[b].state.vel[0]) / (O.time - t0) for s, b in balls.items()}
print("JSON" + json.dumps({"decel_m_s2": out, "hooked": RUN.derived["wall_mu_r_hooked"],
                           "engines": [type(e).__name__ for e in O.engines]}))
