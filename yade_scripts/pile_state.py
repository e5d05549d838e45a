"""A pile run's state: its bookkeeping, compact checkpoints and resume, and the frozen core.

Checkpoint (checkpoint.npz, atomic; a copy checkpoint_<mass>kg.npz at each measured mass): per kernel
its centre of mass (float64), its member sphere centres relative to it, orientation, velocity and
angular velocity (float32), landed / in flight / frozen flags; the kernels waiting for room; the
replay's position (pass, cursor) and the bookkeeping (time, masses, series, piles, the CPU time and
where the wall time went so far, the processes before a resume included); the run's
parameters and the stream's fingerprint. About 90 bytes per 2-sphere kernel: ~8 MB at 40 kg, before
compression (measured at smoke scale: 90 bytes per 1-sphere kernel after it). No contact is stored: a resumed run rebuilds its contacts from the overlaps, so each
contact's tangential (Mindlin) spring and rolling moment restart from zero. Kernels held by static
friction on the flank lose the shear force that held them until their springs reload by a small slip
(micro-metres at these stiffnesses), a slight, one-off relaxation of the pile; tests/test_pile.py
measures the angle after a resume against the seed sd.

Resume: a run whose folder holds a checkpoint.npz made with the same parameters (the stream_file
path aside) and the same stream (fingerprint) continues from it; one made otherwise is ignored
(the run starts afresh and overwrites it).

Frozen core ([rigs.pile] freeze = 1): every FREEZE_EVERY insertions, a landed kernel whose centre lies
deeper than freeze_depth_kernels kernel lengths below the pile's top surface (the highest sphere top
in its column of one kernel length square) and that moves slower than freeze_speed_m_s is made
non-dynamic at rest; its spheres get group mask FROZEN_MASK and the collider avoidSelfInteractionMask
FROZEN_BIT, so frozen kernels no longer collide with each other (their contacts are erased), but
still with the live kernels and the plate. A frozen kernel stays frozen: a growing pile only buries it
deeper.
"""
import json
import shutil

import numpy as np
from yade import InsertionSortCollider, O, Vector3

from yade_scripts import bed

FROZEN_BIT = 2               # collider.avoidSelfInteractionMask: spheres sharing it (and their mask) do not collide
FROZEN_MASK = 1 | FROZEN_BIT
SCALARS = ("t", "pass_k", "cursor", "waited", "dropped", "inserted_kg", "on_plate_kg", "lost_kg", "series", "piles",
           "ticks", "frozen_max")


def fresh():
    """The bookkeeping of a pour that starts now."""
    return {"t": 0.0, "t0": 0.0, "pass_k": 0, "cursor": 0, "waiting": [], "waited": 0, "dropped": 0,
            "flying": set(), "landed": set(), "frozen": set(), "inserted_kg": 0.0, "on_plate_kg": 0.0,
            "lost_kg": 0.0, "series": [], "piles": {}, "ticks": 0, "frozen_max": 0, "cpu_before_s": 0.0,
            "split_before_s": {}}


def write(rig, path, copy=None):
    """Checkpoint of pile rig `rig` to `path` (and a copy to `copy`)."""
    s, ids = rig.s, rig.kernels
    k = len(rig.radii)
    st = bed.states(ids) if ids else {"members": np.zeros((0, k, 3)), **{a: np.zeros((0, n)) for a, n in (
        ("pos", 3), ("ori", 4), ("vel", 3), ("angvel", 3))}}
    w = s["waiting"]
    book = {key: s[key] for key in SCALARS}
    book["cpu_before_s"], book["split_before_s"] = rig.cpu_s_total(), rig.split_total_s()
    tmp = path.with_name(path.stem + ".tmp.npz")
    offsets = (st["members"] - st["pos"][:, None, :]).astype(np.float32)
    np.savez_compressed(tmp, pos=st["pos"], offsets=offsets, ori=st["ori"].astype(np.float32),
                        vel=st["vel"].astype(np.float32), angvel=st["angvel"].astype(np.float32),
                        landed=np.array([i in s["landed"] for i in ids], bool),
                        flying=np.array([i in s["flying"] for i in ids], bool),
                        frozen=np.array([i in s["frozen"] for i in ids], bool),
                        wait_members=np.array([m for m, *_ in w]).reshape(-1, k, 3),
                        wait_vel=np.array([v for _, v, *_ in w]).reshape(-1, 3),
                        wait_angvel=np.array([a for _, _, a, *_ in w]).reshape(-1, 3),
                        wait_since=np.array([x[3] for x in w]), wait_count=np.array([x[4] for x in w], int),
                        book=json.dumps(book), params=json.dumps(rig.p), fingerprint=rig.fingerprint)
    tmp.replace(path)
    if copy is not None:
        shutil.copyfile(path, copy)


def _same_run(made_with, params):
    """Were a checkpoint's parameters these (the stream_file path aside)?"""
    drop = lambda d: {k: v for k, v in d.items() if k != "stream_file"}
    return drop(made_with) == drop(params)


def resume(rig, path):
    """Restore pile rig `rig` from the checkpoint at `path` if it is this run's (module doc); returns
    the time [s] it resumed from, or None (no checkpoint, or another run's)."""
    if not path.is_file():
        return None
    with np.load(path) as data:
        d = {k: data[k] for k in data.files}
    if not _same_run(json.loads(str(d["params"])), rig.p) or str(d["fingerprint"]) != rig.fingerprint:
        print(f"{path}: made with other parameters or another stream; starting afresh")
        return None
    s = rig.s
    book = json.loads(str(d["book"]))
    s.update(book, t0=book["t"])
    for i, members in enumerate(d["pos"][:, None, :] + d["offsets"]):
        kid = bed.add_moving(rig.scene, members, rig.radii, d["vel"][i], d["angvel"][i])
        rig.kernels.append(kid)
        for flag in ("landed", "flying", "frozen"):
            if d[flag][i]:
                s[flag].add(kid)
    for kid in s["frozen"]:
        freeze_kernel(kid)
    if s["frozen"]:
        collider().avoidSelfInteractionMask = FROZEN_BIT
    s["waiting"] = [(m, v, a, float(t), int(n)) for m, v, a, t, n in zip(
        d["wait_members"], d["wait_vel"], d["wait_angvel"], d["wait_since"], d["wait_count"])]
    print(f"resumed from {path} at t = {s['t']:.3f} s: {len(rig.kernels)} kernels, {len(s['frozen'])} frozen")
    return s["t"]


def collider():
    """The scene's InsertionSortCollider."""
    return next(e for e in O.engines if isinstance(e, InsertionSortCollider))


def freeze_kernel(i):
    """Kernel `i` at rest, non-dynamic, its spheres in the frozen group."""
    b = O.bodies[i]
    b.state.vel, b.state.angVel = Vector3(0, 0, 0), Vector3(0, 0, 0)
    b.dynamic = False
    for m in (b.shape.members if b.isClump else [i]):
        O.bodies[m].groupMask = FROZEN_MASK


class Core:
    """The frozen core of a pile (module doc); kernel_len [m], p: the run's parameters."""

    def __init__(self, kernel_len, p):
        self.cell, self.depth, self.speed = kernel_len, p["freeze_depth_kernels"] * kernel_len, p["freeze_speed_m_s"]
        collider().avoidSelfInteractionMask = FROZEN_BIT

    def freeze(self, kernels, landed, frozen):
        """Freeze the landed kernels buried deep and slow; returns the ids frozen now."""
        on = [i for i in kernels if i in landed]
        todo = [i for i in on if i not in frozen]
        if not todo:
            return set()
        c, r = bed.spheres(on)
        keys = np.floor(c[:, :2] / self.cell).astype(np.int64)
        cols, where = np.unique(keys, axis=0, return_inverse=True)
        top = np.full(len(cols), -np.inf)
        np.maximum.at(top, where.ravel(), c[:, 2] + r)
        surface = {tuple(k): h for k, h in zip(cols, top)}
        new = set()
        for i in todo:
            st = O.bodies[i].state
            h = surface.get(tuple(np.floor(np.array([st.pos[0], st.pos[1]]) / self.cell).astype(np.int64)), -np.inf)
            if h - st.pos[2] > self.depth and st.vel.norm() < self.speed:
                new.add(i)
        for i in new:
            freeze_kernel(i)
        both = frozen | new
        pairs = set()
        for i in new:
            b = O.bodies[i]
            for m in (b.shape.members if b.isClump else [i]):
                for it in O.interactions.withBody(m):
                    other = O.bodies[it.id2 if it.id1 == m else it.id1]
                    if (other.clumpId if other.isClumpMember else other.id) in both:
                        pairs.add((it.id1, it.id2))
        for a, b in pairs:
            O.interactions.erase(a, b)
        return new
