"""Run under YADE by test_export: the fragment of `./study export --format yade` (argv[1]) on a
tiny scene, one kernel dropped 0.5 mm onto an acrylic facet, STEPS steps. Prints JSON: the pair
friction angles [rad] and restitution of the contact functors, the clump's and its members' mass,
and the physics of its first real contact."""
import json
import sys

from yade import O

STEPS = 600

exec(open(sys.argv[1]).read())
ids = materials()                                           # noqa: F821 (the fragment's functions)
from geometry import meshes                                 # noqa: E402 (the fragment put the project on sys.path)

add_wall(*meshes.plate((0.0, 0.0, 0.0), 0.1), "acrylic")   # noqa: F821
bottom = min(z - r for _, _, z, r in RUN.template)          # noqa: F821
cid = add_clump((0.0, 0.0, 0.5e-3 - bottom))                 # noqa: F821
start()                                                     # noqa: F821
first = None
for _ in range(STEPS):
    O.step()
    real = [i for i in O.interactions if i.isReal]
    if first is None and real:
        i = real[0]
        first = {"step": O.iter, "tan_friction": i.phys.tangensOfFrictionAngle, "max_bend_pl_m": i.phys.maxBendPl,
                 "member_radius_m": min(i.geom.refR1, i.geom.refR2)}
functors = {f.label: f for f in O.engines[2].physDispatcher.functors}
corn = ids["corn"]
print("JSON" + json.dumps({
    "friction_angle_rad": {name: functors["ip2_corn_wall"].frictAngle(corn, mid) for name, mid in ids.items()},
    "restitution": {name: functors["ip2_corn_wall"].en(corn, mid) for name, mid in ids.items()},
    "corn_corn_eta": functors["ip2_corn_corn"].eta,
    "clump_mass_kg": O.bodies[cid].state.mass,
    "member_masses_kg": [O.bodies[m].state.mass for m in O.bodies[cid].shape.members.keys()],
    "first_contact": first, "z_m": O.bodies[cid].state.pos[2], "dt_s": O.dt}))
