"""`./study bench`, bare part: the settled bed saved by bench.py, stripped to
YADE's own engines (collider, the same contact-law functors, integrator: no
study code, no Python between steps), timed for N steps in one O.run call.

Run: yade -n -x yade_scripts/bench_bare.py BED.yade.gz N   (prints JSON on the last line)
"""
import json
import sys
import time

from yade import ForceResetter, InsertionSortCollider, InteractionLoop, NewtonIntegrator, O

bed_file, steps = sys.argv[1], int(sys.argv[2])
O.load(bed_file)
O.engines = [e for e in O.engines if isinstance(e, (ForceResetter, InsertionSortCollider, InteractionLoop,
                                                    NewtonIntegrator))]
n = sum(1 for b in O.bodies if b.isClumpMember or (b.dynamic and not b.isClump))
c0 = time.process_time()
O.run(steps, True)
cpu = time.process_time() - c0
print("JSON" + json.dumps({"spheres": n, "steps": steps, "cpu_s": cpu, "sphere_steps_per_s": n * steps / cpu,
                           "engines": [type(e).__name__ for e in O.engines]}))
