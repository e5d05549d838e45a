"""`./study bench`, YADE part: the project's own bucket rig (the same Bucket
code a run uses) timed for STUDY_BENCH_STEPS steps in the settled bed and the
same number right after the gate opens. The bed is poured here (and saved as
fill.npz), or loaded from fill_file as a run from a shared fill does; the
settled bed is saved (bed.yade.gz) for the bare-YADE comparison (bench_bare.py).
"""
import os
import time

from yade import O

from core import names
from yade_scripts import bed, scene
from yade_scripts.bucket import Bucket

STEPS = int(os.environ.get("STUDY_BENCH_STEPS", "2000"))


def spheres(kernels):
    return sum(len(O.bodies[i].shape.members) if O.bodies[i].isClump else 1 for i in kernels)


class BucketBench(Bucket):
    """The bucket rig: its fill, then STEPS timed steps settled and STEPS discharging."""

    def timed(self, phase):
        """Run `phase` (a callable) and return sphere-steps per CPU second over it."""
        n0, it0, c0, w0 = spheres(self.kernels), O.iter, time.process_time(), time.time()
        phase()
        n1, steps, cpu = spheres(self.kernels), O.iter - it0, time.process_time() - c0
        return {"spheres_start": n0, "spheres_end": n1, "steps": steps, "cpu_s": cpu, "wall_s": time.time() - w0,
                "sphere_steps_per_s": 0.5 * (n0 + n1) * steps / cpu}

    def discharge_steps(self):
        chunk = max(1, int(0.01 / O.dt))
        start = O.iter
        self.open_gate()
        while O.iter - start < STEPS:
            self.discharge_chunk(min(chunk, STEPS - (O.iter - start)))

    def run(self):
        """Fill (saved as fill.npz unless loaded from one), the bed saved for bench_bare.py, both phases timed."""
        self.filled = self.loose_fill()
        if not self.p["fill_file"]:
            bed.save_fill(self.scene, self.kernels, self.scene.out / names.FILL_NPZ)
        O.save(str(self.scene.out / "bed.yade.gz"))
        self.settled = self.timed(lambda: bed.settle(self.scene, self.kernels, 0.0, STEPS * O.dt * (1 - 1e-9)))
        self.discharge_rate = self.timed(self.discharge_steps)

    def measure(self):
        return {**self.filled, "settled": self.settled, "discharge": self.discharge_rate, "dt_s": O.dt,
                "n_kernels": self.filled["n_clumps_filled"]}

    def save(self, result):
        return scene.Rig.save(self, result)


if __name__ == "__main__":
    scene.main(BucketBench)
