"""`./study bench`, YADE part: the project's own bucket rig (the same Bucket
code a run uses) timed for STUDY_BENCH_STEPS steps in the settled bed and the
same number right after the gate opens. The bed is poured here (and saved as
fill.npz), or loaded from fill_file as a run from a shared fill does; the
settled bed is saved (bed.yade.gz) for the bare-YADE comparison (bench_bare.py).
"""
import os
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[1]))

from yade import O  # noqa: E402

from yade_scripts import bed, scene  # noqa: E402
from yade_scripts.bucket import Bucket  # noqa: E402

STEPS = int(os.environ.get("STUDY_BENCH_STEPS", "2000"))


def spheres(kernels):
    return sum(len(O.bodies[i].shape.members) if O.bodies[i].isClump else 1 for i in kernels)


def timed(rig, phase):
    """Run `phase` (a callable) and return sphere-steps per CPU second over it."""
    n0, it0, c0, w0 = spheres(rig.kernels), O.iter, time.process_time(), time.time()
    phase()
    n1, steps, cpu = spheres(rig.kernels), O.iter - it0, time.process_time() - c0
    return {"spheres_start": n0, "spheres_end": n1, "steps": steps, "cpu_s": cpu, "wall_s": time.time() - w0,
            "sphere_steps_per_s": 0.5 * (n0 + n1) * steps / cpu}


def discharge_steps():
    chunk = max(1, int(0.01 / O.dt))
    rig.open_gate()
    while O.iter - start < STEPS:
        rig.discharge_chunk(min(chunk, STEPS - (O.iter - start)))


RUN = scene.Run("bucket")
rig = Bucket(RUN)
filled = rig.loose_fill()
if not RUN.p["fill_file"]:
    bed.save_fill(RUN, rig.kernels, RUN.out / "fill.npz")
O.save(str(RUN.out / "bed.yade.gz"))
settled = timed(rig, lambda: bed.settle(RUN, rig.kernels, 0.0, STEPS * O.dt * (1 - 1e-9)))
start = O.iter
discharge = timed(rig, discharge_steps)
RUN.finish({**filled, "settled": settled, "discharge": discharge, "dt_s": O.dt, "n_kernels": filled["n_clumps_filled"]})
