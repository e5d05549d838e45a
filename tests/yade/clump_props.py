"""Run under YADE by test_contact_physics: print each template's clump mass and
inertia as YADE computes them in the rig scenes (JSON on the last line)."""
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[2]))

from yade import O  # noqa: E402

from yade_scripts import clumps, scene  # noqa: E402

RUN = scene.Run("drop")
RUN.setup_contacts()
out = {}
for k, shape in enumerate((2, 5, 13)):
    cid = RUN.add_clump((0.1 * k, 0, 0), template=clumps.template(RUN.cfg, shape))
    b = O.bodies[cid]
    out[shape] = {"mass_kg": b.state.mass, "inertia_kg_m2": sorted(b.state.inertia),
                  "member_masses_kg": [O.bodies[i].state.mass for i in b.shape.members]}
print("JSON" + json.dumps(out))
