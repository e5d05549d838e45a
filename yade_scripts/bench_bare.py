"""`./study bench`, bare part: the settled bed saved by bench.py, stripped to
YADE's own engines (collider, the same contact-law functors, integrator: no
study code, no Python between steps), timed for N steps in one O.run call.
Then, for the record of what the native per-pair rolling friction saved, the
same N steps with the per-step Python hook (contact.WallRolling on every wall)
that an earlier version needed.

Run: yade -n -x yade_scripts/bench_bare.py BED.yade.gz N   (prints JSON on the last line)
"""
import json
import sys
import time

from yade import ForceResetter, InsertionSortCollider, InteractionLoop, NewtonIntegrator, O, PyRunner

from yade_scripts.contact import WallRolling

bed_file, steps = sys.argv[1], int(sys.argv[2])
O.load(bed_file)
O.engines = [e for e in O.engines if isinstance(e, (ForceResetter, InsertionSortCollider, InteractionLoop,
                                                    NewtonIntegrator))]
n = sum(1 for b in O.bodies if b.isClumpMember or (b.dynamic and not b.isClump))


def cpu_of(n_steps):
    c0 = time.process_time()
    O.run(n_steps, True)
    return time.process_time() - c0


cpu = cpu_of(steps)
engines = [type(e).__name__ for e in O.engines]
hook = WallRolling(O.engines[2].physDispatcher.functors[0].krot)
hook.add([b.id for b in O.bodies if not b.dynamic and not b.isClump and b.shape.__class__.__name__ == "Facet"], 0.1)
STUDY_WALLS = hook
O.engines = O.engines + [PyRunner(command="STUDY_WALLS.apply()", iterPeriod=1)]
cpu_hook = cpu_of(steps)
print("JSON" + json.dumps({"spheres": n, "steps": steps, "cpu_s": cpu, "sphere_steps_per_s": n * steps / cpu,
                           "engines": engines, "per_step_hook_cpu_ratio": cpu_hook / cpu}))
