"""LIGGGHTS 3.8 throughput on the bench bed, for `./study bench` to set beside YADE's.

What is measured: sphere-steps per second of wall time (atoms x steps / the
"Loop time" LIGGGHTS reports) over `steps` steps of a settled bed, one process,
one thread. YADE's bench divides by CPU time instead, so on a loaded machine
this figure is low by the whole run's CPU/wall ratio (returned as
`cpu_per_wall`; near 1 on an idle core). The bed matches the YADE one: the same kernel template as a rigid
multisphere body (`fix multisphere`), the same box (floor and four side walls
as `wall/gran` planes, no lid), the same fixed time step, the same contact
model family (Hertz + Mindlin tangential history + CDT rolling friction, a
constant-torque mu_r R* F_n cap like ours) and the same neighbour skin as
YADE's default verletDist (half the smallest radius). The kernels are placed
by `fix insert/pack` at rest in a column tall enough for a dilute start,
fall, and settle until KE/mass < KE_STOP (checked every CHECK_S, capped at
SETTLE_CAP_S) before the timed run. Not included: YADE's facet box, gate
engine and the study's own Python, so this is an engine-to-engine figure.
"""
import os
import re
import resource
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

from physics import clumps

INSERT_FRACTION = 0.15   # solid fraction of the insertion column (dilute enough for insert/pack)
KE_STOP = 1e-4           # [J/kg] bed settled when translational KE / mass is below this
CHECK_S = 0.01           # [s] settling check interval
SETTLE_MIN_S = 0.1       # [s] settle at least this long
SETTLE_CAP_S = 3.0       # [s] and at most this long
GRANULAR_SI = """\
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
soft_particles yes
hard_particles yes
"""                       # the opening lines of a granular LIGGGHTS input in SI units (bench and crosscheck)
SEEDS = (15485863, 32452843, 49979687)   # primes > 10000, as LIGGGHTS asks
LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.M)
SHORT = re.compile(r"^SHORT .*", re.M)
SETTLED = re.compile(r"^SETTLED step (\d+) ke_per_kg (\S+)", re.M)


def sphere_steps_per_s(template, n_kernels, box_mm, material, dt, steps, workdir, timeout=1800):
    """Time `steps` LIGGGHTS steps of a settled bed of `n_kernels` clumps of `template`
    ([x, y, z, r] member spheres [m]) in a box of `box_mm` = (length, width,
    fill height) [mm]; returns the rate and run record, or None without liggghts."""
    exe = shutil.which("liggghts")
    if exe is None:
        return None
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    script = workdir / "in.bench"
    script.write_text(input_script(np.asarray(template, float), n_kernels, box_mm, material, dt, steps))
    log = workdir / "log.liggghts"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cpu0, wall0 = children_cpu_s(), time.monotonic()
    done = subprocess.run([exe, "-in", script.name, "-log", log.name, "-echo", "none"],
                          cwd=workdir, env=env, capture_output=True, text=True, timeout=timeout)
    cpu_per_wall = (children_cpu_s() - cpu0) / (time.monotonic() - wall0)
    text = log.read_text() if log.is_file() else ""
    short = SHORT.search(text)
    if short:
        raise RuntimeError(f"insert/pack placed only {short.group(0)[6:]}; lower INSERT_FRACTION")
    if done.returncode != 0 or not SETTLED.search(text):
        raise RuntimeError(f"liggghts failed (rc {done.returncode}), see {log}:\n{text[-2000:]}{done.stderr[-2000:]}")
    return {**parse_log(text, steps), "model": "multisphere", "input": str(script), "cpu_per_wall": cpu_per_wall}


def children_cpu_s():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def parse_log(text, steps):
    """Rate of the last (timed) run, settling record and version from a LIGGGHTS log."""
    loops = LOOP.findall(text)
    loop_s, _, n, atoms = loops[-1]
    loop_s, n, atoms = float(loop_s), int(n), int(atoms)
    if n != steps:
        raise RuntimeError(f"timed run has {n} steps, expected {steps}")
    settle_step, ke = SETTLED.search(text).groups()
    version = re.search(r"^LIGGGHTS \((.*)\)", text, re.M)
    return {"sphere_steps_per_s": atoms * n / loop_s, "atoms": atoms, "steps": n, "loop_time_s": loop_s,
            "settle_steps": int(settle_step), "settled_ke_per_kg": float(ke),
            "version": version.group(1) if version else None}


def input_script(template, n_kernels, box_mm, m, dt, steps):
    """The LIGGGHTS input: box, walls, materials, multisphere insertion, settling loop, timed run."""
    L, W, H = (x * 1e-3 for x in box_mm)
    h_ins = max(H, n_kernels * clumps.naive_volume(template) / (INSERT_FRACTION * L * W))
    pad, top = template[:, 3].max(), 1.1 * h_ins
    chunk, expected = max(1, round(CHECK_S / dt)), n_kernels * len(template)
    spheres = " ".join(f"{x:.6g} {y:.6g} {z:.6g} {r:.6g}" for x, y, z, r in template)
    walls = [("x0", "xplane 0"), ("x1", f"xplane {L:.6g}"), ("y0", "yplane 0"), ("y1", f"yplane {W:.6g}"),
             ("z0", "zplane 0")]
    return f"""\
# written by bench/liggghts.py
{GRANULAR_SI}
region domain block {-pad:.6g} {L + pad:.6g} {-pad:.6g} {W + pad:.6g} {-pad:.6g} {top:.6g} units box
create_box 2 domain
neighbor {0.5 * template[:, 3].min():.6g} bin
neigh_modify delay 0

{materials(m)}
pair_style gran model hertz tangential history rolling_friction cdt
pair_coeff * *
timestep {dt:.9g}
fix gravi all gravity {m['gravity_m_s2']:.6g} vector 0.0 0.0 -1.0
""" + "".join(f"fix wall_{name} all wall/gran model hertz tangential history rolling_friction cdt "
              f"primitive type 2 {plane}\n" for name, plane in walls) + f"""
fix kernel all particletemplate/multisphere {SEEDS[0]} atom_type 1 density constant {m['density_kg_m3']:.6g} &
    nspheres {len(template)} ntry 1000000 spheres {spheres} type 1
fix pdd all particledistribution/discrete {SEEDS[1]} 1 kernel 1.0
fix ms all multisphere allow_group_and_set yes
region column block 0 {L:.6g} 0 {W:.6g} 0 {h_ins:.6g} units box
fix ins all insert/pack seed {SEEDS[2]} distributiontemplate pdd maxattempt 1000 insert_every once &
    overlapcheck yes all_in yes vel constant 0 0 0 region column particles_in_region {n_kernels}

compute ke all ke
variable kepm equal c_ke/mass(all)
variable t equal step
thermo_style custom step atoms c_ke
thermo {chunk}
run 1
unfix ins
variable n equal atoms
if "${{n}} < {expected}" then "print 'SHORT ${{n}} atoms inserted of {expected}'" "jump SELF end"
label settle
run {chunk}
if "(${{t}} >= {round(SETTLE_MIN_S / dt)} && ${{kepm}} < {KE_STOP:g}) || ${{t}} >= {round(SETTLE_CAP_S / dt)}" &
    then "jump SELF settled"
jump SELF settle
label settled
print "SETTLED step ${{t}} ke_per_kg ${{kepm}}"

thermo {steps}
run {steps}
label end
"""


def materials(m):
    """property/global lines for atom types 1 = corn, 2 = wall (wall-wall pairs never occur)."""
    return type_properties([m["young_pa"], m["wall_young_pa"]], [m["poisson"], m["wall_poisson"]],
                           [m["restitution"], m["wall_restitution"]], [m["friction"], m["wall_friction"]],
                           [m["rolling_friction"], m["wall_rolling_friction"]])


def type_properties(young, poisson, restitution, friction, rolling_friction):
    """property/global lines for atom types 1 = corn, 2.. = walls: per type its Young's modulus [Pa]
    and Poisson's ratio, and its pair value with corn (index 0 = corn-corn). Wall-wall pairs never
    occur; they repeat the later wall's corn pair so that every matrix is symmetric."""
    def pairs(values):
        n = len(values)
        return f"{n} " + " ".join(f"{values[max(i, j)]:.6g}" for i in range(n) for j in range(n))
    return "\n".join([
        "fix m1 all property/global youngsModulus peratomtype " + " ".join(f"{y:.6g}" for y in young),
        "fix m2 all property/global poissonsRatio peratomtype " + " ".join(f"{v:.6g}" for v in poisson),
        "fix m3 all property/global coefficientRestitution peratomtypepair " + pairs(restitution),
        "fix m4 all property/global coefficientFriction peratomtypepair " + pairs(friction),
        "fix m5 all property/global coefficientRollingFriction peratomtypepair " + pairs(rolling_friction),
    ])
