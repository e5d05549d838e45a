"""Granular bed operations in a YADE scene: pour (or load a saved fill), settle,
strike off, remove, and read back the particles for measuring (numpy arrays for postproc)."""
import json

import numpy as np
from yade import O, Quaternion, Vector3

from core import names
from core import params as P
from physics import fill

COLUMN_FACTOR = 3.0          # pouring column height / fill height (dilute enough for random addition)
IN_FLIGHT_M_S = 0.3          # [m/s] kernels faster than this are falling, not part of a pile


def pour(run, inside, lo, hi, n, existing=None, curve_order=False):
    """Place `n` kernels by random sequential addition (yade_scripts.fill), clear
    of the `existing` (centres, radii) spheres, and append them (in space-filling curve order with
    `curve_order`: in_curve_order); returns their ids."""
    pos, quats = fill.place(run.template, inside, lo, hi, n, run.rng, existing)
    if curve_order and len(pos):
        order = in_curve_order(run, pos)
        pos, quats = pos[order], quats[order]
    return [run.add_clump(tuple(p), Quaternion(*map(float, q))) for p, q in zip(pos, quats)]


def in_curve_order(run, centres):
    """Indices that put kernel `centres` (n, 3) [m] in space-filling curve order (fill.spatial_order) on
    cubes of the kernel's largest member sphere diameter."""
    return fill.spatial_order(centres, 2 * run.template[:, 3].max())


def pour_or_load(run, inside, lo, hi, n):
    """Kernels of the rig's fill: `n` poured in space-filling curve order (neighbours at nearby body
    ids: a quick bucket steps 1.18x faster than in placing order, README Performance) or, when
    run.p["fill_file"] names a saved fill, that fill's kernels where they settled (load_fill)."""
    return load_fill(run, run.p["fill_file"]) if run.p["fill_file"] else pour(run, inside, lo, hi, n,
                                                                              curve_order=True)


def save_fill(run, ids, path):
    """Write the settled kernels `ids` (member sphere centres [m], radii [m], kernel index) and the
    parameters they were made with to `path` (.npz, atomic). Kernels are written in space-filling
    curve order (fill.spatial_order): a run that loads them steps faster than in pouring order
    (README, Performance)."""
    centre = np.array([tuple(O.bodies[i].state.pos) for i in ids]).reshape(-1, 3)
    ids = [ids[k] for k in in_curve_order(run, centre)]
    c, r = spheres(ids)
    owner = np.repeat(np.arange(len(ids)), member_counts(ids))
    tmp = path.with_name(path.stem + ".tmp.npz")
    np.savez_compressed(tmp, centres=c, radii=r, kernel=owner, params=json.dumps(run.p))
    tmp.replace(path)


def load_fill(run, path):
    """Append the kernels of a fill saved by save_fill, at rest; returns their ids.
    Exits with code 2 when the fill was made with other parameters than the pair properties
    (another rig size, kernel, seed, density, time step, ...)."""
    data = np.load(path)
    made_with = json.loads(str(data["params"]))
    bad = P.fill_mismatch(made_with, run.p)
    if bad:
        print(f"fill_file {path}: made with " + ", ".join(f"{k} = {a!r} where this run has {b!r}" for k, a, b in bad))
        raise SystemExit(2)
    c, r, owner = data["centres"], data["radii"], data["kernel"]
    cuts = np.flatnonzero(np.diff(owner)) + 1
    return [run.add_kernel(zip(cc, rr)) for cc, rr in zip(np.split(c, cuts), np.split(r, cuts))]


def stop_if_fill_only(run, ids, record):
    """A save_fill run ends here: fill.npz in the run folder, result.json = the fill `record`, exit 0."""
    if run.p["save_fill"]:
        save_fill(run, ids, run.out / names.FILL_NPZ)
        run.finish(dict(record, fill_file=str(run.out / names.FILL_NPZ)))
        raise SystemExit(0)


def settle(run, ids, ke_stop, cap_s, check_s=0.01, min_s=0.0):
    """Advance until the kinetic energy of `ids` per kg drops below `ke_stop`
    [J/kg] (after at least `min_s`), or `cap_s` of simulated time has passed.
    Returns 'ke' or 'time_cap'."""
    t0, chunk = O.time, max(1, int(check_s / O.dt))
    while O.time - t0 < cap_s:
        run.advance(chunk)
        run.check_time("settling")
        if O.time - t0 >= min_s and kinetic_energy_per_kg(ids) < ke_stop:
            return "ke"
    return "time_cap"


def settle_and_strike(run, kernels, fill_height):
    """Settle poured `kernels` (KE criterion after 0.1 s, run.p ke_stop_j_per_kg / fill_time_cap_s),
    strike off those above `fill_height` [m], settle again; returns (kept ids, what stopped the first settling).
    A loaded fill (run.p fill_file) settles under this run's friction from its first step on."""
    ke_stop, cap = run.p["ke_stop_j_per_kg"], run.p["fill_time_cap_s"]
    stop = settle(run, kernels, ke_stop, cap, min_s=0.0 if run.p["fill_file"] else 0.1)
    kept, excess = split(kernels, lambda x, y, z: z <= fill_height)
    remove(excess)
    settle(run, kept, ke_stop, cap)
    return kept, stop


def kinetic_energy_per_kg(ids):
    """(translational + rotational kinetic energy) / mass of bodies `ids` [J/kg]."""
    ke, mass = 0.0, 0.0
    for i in ids:
        s = O.bodies[i].state
        w = s.ori.conjugate() * s.angVel
        ke += 0.5 * s.mass * s.vel.squaredNorm() + 0.5 * (s.inertia[0] * w[0] ** 2 + s.inertia[1] * w[1] ** 2
                                                            + s.inertia[2] * w[2] ** 2)
        mass += s.mass
    return ke / mass if mass else 0.0


def remove(ids):
    """Erase kernels (with their member spheres); returns their total mass [kg]."""
    mass = 0.0
    for i in ids:
        mass += O.bodies[i].state.mass
        O.bodies.erase(i, True)
    return mass


def split(ids, keep):
    """(kept, others): ids whose centre of mass satisfies keep(x, y, z)."""
    kept, others = [], []
    for i in ids:
        (kept if keep(*O.bodies[i].state.pos) else others).append(i)
    return kept, others


def total_mass(ids):
    """Mass of bodies `ids` [kg]."""
    return sum(O.bodies[i].state.mass for i in ids)


def touching(i):
    """Kernel `i` has at least one real contact (it is not in free flight)."""
    b = O.bodies[i]
    return any(it.isReal for m in (b.shape.members if b.isClump else [i]) for it in O.interactions.withBody(m))


def on_ground(ids, speed=IN_FLIGHT_M_S):
    """The kernels of `ids` not in flight: slower than `speed` [m/s] and touching something."""
    return [i for i in ids if O.bodies[i].state.vel.norm() < speed and touching(i)]


def states(ids):
    """Kernel states of `ids` (all of one template) as arrays: members (n, k, 3) member sphere centres,
    pos (n, 3) centre of mass [m], ori (n, 4) w x y z (minieigen indexes x y z w), vel (n, 3) [m/s], angvel (n, 3) [rad/s, world frame],
    mass (n,) [kg]."""
    c, _ = spheres(ids)
    get = [O.bodies[i].state for i in ids]
    return {"members": c.reshape(len(ids), -1, 3), "pos": np.array([tuple(s.pos) for s in get]).reshape(-1, 3),
            "ori": np.array([(s.ori[3], s.ori[0], s.ori[1], s.ori[2]) for s in get]).reshape(-1, 4),
            "vel": np.array([tuple(s.vel) for s in get]).reshape(-1, 3),
            "angvel": np.array([tuple(s.angVel) for s in get]).reshape(-1, 3),
            "mass": np.array([s.mass for s in get])}


def add_moving(run, members, radii, vel, angvel):
    """Append one kernel of member centres `members` (k, 3) and radii [m] moving at `vel` [m/s] and
    turning at `angvel` [rad/s]; returns its id."""
    i = run.add_kernel(zip(map(tuple, members), radii))
    s = O.bodies[i].state
    s.vel, s.angVel = Vector3(*map(float, vel)), Vector3(*map(float, angvel))
    return i


def kernel_of(body_id, kernels):
    """The kernel (clump or lone sphere) among `kernels` that body `body_id` belongs to, else None (a wall)."""
    b = O.bodies[body_id]
    k = b.clumpId if b.isClumpMember else body_id
    return k if k in kernels else None


def member_counts(ids):
    """Number of spheres of each kernel in `ids` (1 for a lone sphere)."""
    return [len(O.bodies[i].shape.members) if O.bodies[i].isClump else 1 for i in ids]


def spheres(ids):
    """Member sphere centres (n, 3) [m] and radii (n,) [m] of kernels `ids`."""
    members = []
    for i in ids:
        b = O.bodies[i]
        members.extend(b.shape.members if b.isClump else [i])
    c = np.array([tuple(O.bodies[j].state.pos) for j in members]).reshape(-1, 3)
    r = np.array([O.bodies[j].shape.radius for j in members])
    return c, r


def snapshot(path, ids):
    """Particles of `ids` as a VTK point cloud with radius and kernel id (ParaView: Glyph by radius);
    nothing is written for no particles."""
    from geometry.export import write_spheres
    if not ids:
        return
    c, r = spheres(ids)
    write_spheres(path, c, r, kernel=np.repeat(np.array(ids, float), member_counts(ids)))
