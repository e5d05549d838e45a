"""The grain auger of yade_scripts/auger.py in LIGGGHTS 3.8, run from the same run document
(core.params.child_input: params, setup, lab), for a code-to-code check of the mass flow.

As in the YADE rig:
* geometry: the meshes of geometry.auger.build with the rig's arguments (or the user's screw
  STL), written as STL into the work folder and read by `fix mesh/surface`; all four walls in one
  `fix wall/gran`: screw, tube and hopper of smooth steel (atom type 2, pairs cs_*), the plate of
  steel plate (type 3, cp_*); corn is type 1 (cc_*);
* the screw turns at rpm about info["conveying_spin_axis"] by the right-hand rule, as YADE's
  RotationEngine with angularVelocity = +omega: `fix move/mesh rotate ... period 60/rpm` moves
  the mesh with velocity omega x r, omega along the given axis (LIGGGHTS' mesh_mover_rotation),
  so the grain goes to +x (checked: the axis reversed, the smoke rig discharges nothing in 0.5 s);
* contacts: Hertz normal, Mindlin tangential with history and Coulomb cap, damping from each
  pair's restitution, constant-torque rolling resistance (`rolling_friction cdt`) whose wall cap
  is mu_r R Fn with R the member sphere radius; Young's modulus from shear modulus and Poisson's
  ratio (physics.elastic.young), corn density p["density_kg_m3"], the doc's gravity;
* kernel: the clump template as a rigid `fix multisphere` body, inserted in random orientation;
  LIGGGHTS' random generators are seeded from the run's seed (seeds()), so seeds give the scatter;
* time step: p["dt_rayleigh_fraction"] x the Rayleigh time of the smallest member sphere;
* flood feed: every FEED_S, the top SLAB_M of the hopper over the intake (x in [0, intake],
  |y| < R sin 60 deg) receives at most feed_rate_kg_s x FEED_S worth of kernels (YADE's count
  per refill) in the free space clear of the grain there: `fix insert/rate/region` with that
  count every FEED_S of steps and an overlap check. Chosen over insert/pack, which tops the
  region up to a target, because it keeps YADE's rule (a cap per refill, not per region); the
  default cap is far more than the slab holds, so the slab refills full and the hopper stays
  flooded (LIGGGHTS warns "Less insertions than requested" at each refill: expected);
* the discharged mass every FEED_S, read at sample_hz and fitted by postproc.massflow (resample,
  steady_rate with steady_window_s and steady_tol), the capacity estimate at the lab bulk density.

What differs, and why:
* rolling between two kernels: LIGGGHTS' cdt lever is r1 r2 / (r1 + r2), YADE's (r1 + r2) / 2,
  so cc_roll is multiplied by their ratio averaged over the template's member-radius pairs
  (roll_lever: 2 for equal radii, 2.05 for the 2-sphere kernel) to give the same torque cap.
  Walls need no factor (both use the member radius). cdt is a constant torque against the
  relative spin; YADE's is a stiff elastic-plastic spring saturating at the same cap.
* rolling at a wall: LIGGGHTS' cdt turns against the kernel's own spin (wr = omega_i: the
  mesh's motion does not enter, LIGGGHTS-PUBLIC surface_model_default.h, rolling_model_cdt.h),
  YADE's law against the spin relative to the facet, which turns with the screw (RotationEngine
  sets its angVel). On the tube and hopper the two agree; on the screw a kernel that turns with
  it is braked in LIGGGHTS and not in YADE (README, code-to-code check).
* counting: `fix massflow/mesh` (count once) on a square at x = length covering the outlet
  (half side OUTLET_MARGIN x R) counts each member sphere as its centre crosses, weighted by its
  share of the kernel's volume; YADE counts a kernel whole once its centre of mass is past
  x = length. The totals differ by the kernels straddling the outlet at that instant.
* removal: massflow/mesh refuses `delete_atoms yes` with multisphere bodies, so every FEED_S
  `delete_atoms region` removes the kernels with a member centre below z = -R - (largest
  member-centre spacing): all their members are then out of the tube and below it, i.e. counted
  in full; fix multisphere deletes the rest of a body that lost a member. YADE removes a counted
  kernel once its centre of mass is below z = -R. The plate is in the scene as in the YADE rig;
  in both, no kernel reaches it.
* only the mass flow is mirrored (YADE's keep_pile = "no"): no pile angles; keep_pile = "yes"
  is refused.
* the run lasts time_cap_s; the YADE rig stops once steady_rate's rule holds (or at the cap), so
  t_end_s and the end of the fit window differ, the rule and the fit do not.
* insertion: LIGGGHTS keeps a kernel's whole bounding sphere in the slab (all_in) and makes
  MAX_ATTEMPTS tries per kernel asked for; YADE's random sequential addition keeps each member
  sphere in it and stops after 2000 misses in a row. In the smoke rig's empty slab: 72 kernels
  (LIGGGHTS) against 86 (physics.fill.place).
* the simulation box spans the rig and the plate's square around the outlet; the plate's one
  covering triangle overhangs it (LIGGGHTS warns "Not all nodes of fix mesh inside simulation
  box" and keeps the element, whose centroid is inside).
* n_clumps_max: the kernels after each FEED_S of conveying, before removal; YADE counts them
  after each refill.
"""
import math
import os
import re
import shutil
import time
from pathlib import Path

import numpy as np

from bench.liggghts import GRANULAR_SI, type_properties
from core.names import SURFACE_PAIR
from geometry import auger as auger_mesh
from geometry import export
from geometry.meshes import rectangle
from physics import clumps, elastic
from postproc import massflow
from runs import launch, procs

FEED_S, SLAB_M = auger_mesh.FEED_S, auger_mesh.SLAB_M   # the YADE rig's refill interval and slab
OUTLET_MARGIN = 1.1       # half side of the counting square / tube radius
MAX_ATTEMPTS = 50         # insertion tries per requested kernel (LIGGGHTS' default)
BOX_PAD_M = 0.01          # [m] simulation box beyond the rig
TIME = "/usr/bin/time"     # GNU time (Debian package time): the CPU time of the one LIGGGHTS process
FLOW = re.compile(r"^FLOW (\d+) (\S+) (\d+)$", re.M)
VERSION = re.compile(r"^LIGGGHTS \((.*)\)", re.M)
MESHES = {"screw": 2, "tube": 2, "hopper": 2, "plate": 3}   # part -> atom type of its material
AUGER_WALLS = ("smooth_steel", "steel_plate")                # wall materials of atom types 2, 3


def run_auger(doc, workdir, timeout=None, root=None):
    """Run the auger of run document `doc` (core.params.child_input, keep_pile = "no") in LIGGGHTS
    in `workdir`, killed after `timeout` [s] of wall time (None: no limit), listed as a child under the
    results folder `root` (runs.procs; default `workdir`). Returns the result dict
    (the YADE auger's key names, SI units), or None when liggghts is not on PATH; RuntimeError with
    the log tail when LIGGGHTS fails or is killed; ValueError for keep_pile = "yes"."""
    if doc["params"]["keep_pile"] != "no":
        raise ValueError("bench.crosscheck mirrors the mass flow only (keep_pile = 'no'), "
                         f"not keep_pile = {doc['params']['keep_pile']!r}")
    exe = shutil.which("liggghts")
    if exe is None:
        return None
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    rig = derive(doc)
    write_meshes(rig, workdir)
    script = workdir / "in.auger"
    script.write_text(input_script(doc, rig))
    text, cpu_s, wall_s = run_liggghts(exe, script, rig["chunks"], timeout, root)
    steps, mass, atoms = parse_flow(text)
    version = VERSION.search(text)
    return {**measure(doc, steps * rig["dt"], mass, atoms // len(rig["template"])),
            "cpu_s": cpu_s, "wall_s": wall_s, "dt_s": rig["dt"], "clump_mass_kg": rig["clump_mass"],
            "liggghts_version": version.group(1) if version else None, "input": str(script)}


def run_liggghts(exe, script, chunks, timeout, root=None):
    """Run `script` with one thread in its folder through runs.launch (its own process group, listed
    under the results folder `root`, default the folder): (log text, CPU s of that process, wall s);
    RuntimeError with the log tail unless it ends normally after `chunks` FEED_S chunks."""
    folder = script.parent
    log, cpu_file, out = folder / "log.liggghts", folder / "cpu_s.txt", folder / "liggghts.out"
    cmd = [TIME, "-f", "%U %S", "-o", cpu_file.name, exe, "-in", script.name, "-log", log.name, "-echo", "none"]
    wall0 = time.monotonic()
    rc = launch.start(cmd, folder, out, root or folder, env=dict(os.environ, OMP_NUM_THREADS="1"), timeout=timeout)
    wall_s = time.monotonic() - wall0
    status = f"killed after {timeout} s" if rc == procs.EXIT_TIMEOUT else f"rc {rc}"
    text = log.read_text(errors="replace") if log.is_file() else ""   # LIGGGHTS may write stray bytes
    if rc != 0 or len(FLOW.findall(text)) != chunks:
        tail = out.read_text(errors="replace")[-2000:] if out.is_file() else ""
        raise RuntimeError(f"liggghts failed ({status}), see {log}:\n{text[-2000:]}{tail}")
    cpu_s = sum(float(v) for v in cpu_file.read_text().split()[-2:])      # user + system [s]
    return text, cpu_s, wall_s


def derive(doc):
    """Rig numbers from the run document, as yade_scripts/auger.py and scene.py derive them:
    meshes and info, template [m], time step [s], clump mass [kg], steps per FEED_S, chunks,
    kernels per refill, tube radius R [m], slab corners [m], removal level z_gone [m] (module doc)."""
    p, setup = doc["params"], doc["setup"]
    top = p["hopper_height_mm"] * 1e-3
    parts, info = auger_mesh.build(p, hopper_height=top, plate_drop=p["plate_drop_mm"] * 1e-3,
                                   plate_size=p["plate_size_mm"] * 1e-3)
    if p["screw_stl"]:                                      # the user's screw replaces the built one
        parts["screw"] = auger_mesh.from_stl(setup["screw_stl_path"], p["stl_scale"])
    template = np.asarray(setup["clumps_mm"][str(p["shape"])], float) * 1e-3
    corn = setup["materials"]["corn"]
    dt = p["dt_rayleigh_fraction"] * elastic.rayleigh_time(template[:, 3].min(), p["density_kg_m3"],
                                                           corn["shear_modulus_pa"], corn["poisson"])
    mass = clumps.mass_properties(template, p["density_kg_m3"], cell=template[:, 3].min() / 25)["mass_kg"]
    chunk = max(1, int(FEED_S / dt))
    radius = p["tube_inner_diameter_mm"] * 0.5e-3
    half_w = radius * math.sin(math.radians(auger_mesh.OPENING_HALF_ANGLE_DEG))
    spacing = max(np.linalg.norm(a[:3] - b[:3]) for a in template for b in template)
    return {"parts": parts, "info": info, "template": template, "dt": dt, "clump_mass": mass, "chunk": chunk,
            "chunks": math.ceil(p["time_cap_s"] / (chunk * dt) - 1e-9),
            "per_refill": max(1, int(p["feed_rate_kg_s"] * FEED_S / mass)), "R": radius, "z_gone": -radius - spacing,
            "slab": ((0.0, -half_w, top - SLAB_M), (p["intake_length_mm"] * 1e-3, half_w, top))}


def write_meshes(rig, workdir):
    """auger_<part>.stl (and .vtk) of the rig, and the counting square auger_outlet.stl, in `workdir`."""
    auger_mesh.export(rig["parts"], workdir)
    h = OUTLET_MARGIN * rig["R"]
    square = rectangle((rig["info"]["length_m"], -h, -h), (0, 1, 0), (0, 0, 1), 2 * h, 2 * h)
    export.write_mesh(Path(workdir) / "auger_outlet.stl", *square)


def roll_lever(template):
    """Mean over member-radius pairs of YADE's sphere-sphere rolling lever (r1 + r2) / 2 over
    LIGGGHTS' cdt lever r1 r2 / (r1 + r2): the factor on cc_roll that gives YADE's torque cap."""
    r = template[:, 3]
    ri, rj = np.meshgrid(r, r)
    return float(np.mean((ri + rj) ** 2 / (2 * ri * rj)))


def materials(doc, template, walls=AUGER_WALLS):
    """property/global lines: type 1 corn, then one type per wall material of `walls` (default the
    auger's: 2 smooth steel, pairs cs_*; 3 steel plate, cp_*)."""
    p, mats = doc["params"], doc["setup"]["materials"]
    names = ("corn", *walls)
    young = [elastic.young(mats[n]["shear_modulus_pa"], mats[n]["poisson"]) for n in names]
    pair = {f: [p[f"{k}_{f}"] for k in ("cc", *(SURFACE_PAIR[w] for w in walls))] for f in ("rest", "stat", "roll")}
    pair["roll"][0] *= roll_lever(template)
    return type_properties(young, [mats[n]["poisson"] for n in names], pair["rest"], pair["stat"], pair["roll"])


def box(rig, p):
    """Simulation box corners [m]: the rig (hopper top, intake end) and the plate's square."""
    half = p["plate_size_mm"] * 0.5e-3
    lo = (-BOX_PAD_M, -half, rig["info"]["plate_z_m"] - BOX_PAD_M)
    hi = (rig["info"]["length_m"] + half, half, p["hopper_height_mm"] * 1e-3 + BOX_PAD_M)
    return lo, hi


def seeds(seed):
    """Three primes > 10000 (as LIGGGHTS asks) for the template, distribution and insertion generators of
    run seed `seed` (a non-negative integer): the first primes from 10007 + 3000 (seed mod 700000), one per
    1000, so that they stay below INT_MAX, as LIGGGHTS also asks (seeds 700000 apart share their primes)."""
    def next_prime(n):
        while any(n % d == 0 for d in range(2, math.isqrt(n) + 1)):
            n += 1
        return n
    return tuple(next_prime(10007 + 3000 * (seed % 700_000) + 1000 * k) for k in range(3))


def kernel(t, density, seed):
    """Template lines of the kernel t ([x, y, z, r] rows [m]) at `density` [kg/m3], its generator seeded
    with the prime `seed`: a rigid multisphere body,
    or a plain sphere for a 1-sphere kernel (LIGGGHTS refuses a multisphere of one sphere), each with its
    integrator (fix multisphere moves the bodies; nve/sphere the plain spheres)."""
    if len(t) == 1:
        return (f"fix kernel all particletemplate/sphere {seed} atom_type 1 density constant {density:.6g} "
                f"radius constant {t[0, 3]:.6g}\nfix integrate all nve/sphere\n")
    spheres = " ".join(f"{x:.6g} {y:.6g} {z:.6g} {r:.6g}" for x, y, z, r in t)
    return (f"fix kernel all particletemplate/multisphere {seed} atom_type 1 density constant {density:.6g} &\n"
            f"    nspheres {len(t)} ntry 1000000 spheres {spheres} type 1\nfix ms all multisphere\n")


def input_script(doc, rig):
    """The LIGGGHTS input: box, materials, meshes, spinning screw, feed, counting, FEED_S loop."""
    p, t = doc["params"], rig["template"]
    lo, hi, primes = *box(rig, p), seeds(p["seed"])
    s0, s1 = rig["slab"]
    meshes = "".join(f"fix {name} all mesh/surface file auger_{name}.stl type {typ}\n" for name, typ in MESHES.items())
    return f"""\
# written by bench/crosscheck.py
{GRANULAR_SI}
region domain block {lo[0]:.6g} {hi[0]:.6g} {lo[1]:.6g} {hi[1]:.6g} {lo[2]:.6g} {hi[2]:.6g} units box
create_box 3 domain
neighbor {0.5 * t[:, 3].min():.6g} bin
neigh_modify delay 0

{materials(doc, t)}
pair_style gran model hertz tangential history rolling_friction cdt
pair_coeff * *
timestep {rig['dt']:.9g}
fix gravi all gravity {doc['setup']['numerics']['gravity_m_s2']:.6g} vector 0.0 0.0 -1.0

{meshes}fix walls all wall/gran model hertz tangential history rolling_friction cdt mesh n_meshes {len(MESHES)} &
    meshes {' '.join(MESHES)}
{spin(rig['info']['conveying_spin_axis'], p['rpm'])}

{kernel(t, p['density_kg_m3'], primes[0])}fix pdd all particledistribution/discrete {primes[1]} 1 kernel 1.0
region slab block {s0[0]:.6g} {s1[0]:.6g} {s0[1]:.6g} {s1[1]:.6g} {s0[2]:.6g} {s1[2]:.6g} units box
fix feed all insert/rate/region seed {primes[2]} distributiontemplate pdd nparticles INF &
    particlerate {rig['per_refill'] / (rig['chunk'] * rig['dt']):.9g} insert_every {rig['chunk']} &
    overlapcheck yes all_in yes maxattempt {MAX_ATTEMPTS} orientation random vel constant 0 0 0 region slab

fix outlet all mesh/surface file auger_outlet.stl type 2
fix out all massflow/mesh mesh outlet vec_side 1 0 0 count once
region gone block INF INF INF INF INF {rig['z_gone']:.6g} units box

variable s equal step
variable m equal f_out[1]
variable n equal atoms
thermo_style custom step atoms
thermo {rig['chunk']}
label feed
run {rig['chunk']} post no
print "FLOW ${{s}} ${{m}} ${{n}}"
delete_atoms region gone compress no
if "${{s}} < {rig['chunk'] * rig['chunks']}" then "jump SELF feed"
"""


def spin(axis, rpm):
    """The move/mesh line that turns the screw at `rpm` about `axis` (right-hand rule); none at 0 rpm."""
    if rpm == 0:
        return "# screw at rest (rpm = 0)"
    return ("fix spin all move/mesh mesh screw rotate origin 0 0 0 axis " + " ".join(f"{a:g}" for a in axis)
            + f" period {60.0 / rpm:.9g}")


def parse_flow(text):
    """(steps, cumulative discharged mass [kg], atoms) of the FLOW lines of a LIGGGHTS log."""
    rows = FLOW.findall(text)
    return (np.array([int(r[0]) for r in rows]), np.array([float(r[1]) for r in rows]),
            np.array([int(r[2]) for r in rows]))


def measure(doc, t, m, kernels):
    """Mass flow as the YADE rig reports it (postproc.massflow.flow_result) and the most kernels in
    the scene; t [s], m [kg] cumulative discharged mass, kernels in the scene at t."""
    return {**massflow.flow_result(t, m, doc["params"], doc["lab"]["bulk_density_kg_m3"]),
            "n_clumps_max": int(kernels.max())}
