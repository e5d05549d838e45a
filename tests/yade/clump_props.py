"""Run under YADE by test_contact_physics: print each template's clump mass and
inertia as YADE computes them in the rig scenes (JSON on the last line)."""
import json

from yade import O

from yade_scripts import scene

RUN = scene.Run()
RUN.setup_contacts()
out = {}
for k, shape in enumerate((2, 5, 13)):
    cid = RUN.add_clump((0.1 * k, 0, 0), template=RUN.clump(shape))
    b = O.bodies[cid]
    out[shape] = {"mass_kg": b.state.mass, "inertia_kg_m2": sorted(b.state.inertia),
                  "member_masses_kg": [O.bodies[i].state.mass for i in b.shape.members]}
print("JSON" + json.dumps(out))
