"""The auger's outlet stream as a record, and the rule that replays it for as long as a pile needs
(plain numpy; lengths in metres, times in seconds).

Record (stream.npz, written by yade_scripts/auger.py with keep_pile = "stream"): every kernel that
left the tube during `duration_s` of steady flow, in the state it had when it was first seen (every
FEED_S) below the record plane, record_drop_mm under the outlet's lower edge: falling free, clear of
the tube and of the kernels the screw still pushes out of it, so that its flight from there is
ballistic but for collisions (recorded at the tube's end instead, kernels still pushed from behind
were carried into the path of the next ones: docs/validation.md). Time `t_s` (from the window's
start), member sphere centres `members` (n, k, 3),
velocity `vel`, angular velocity `angvel` (n, 3, world frame), orientation `ori` (n, 4, w x y z),
the clump `template` (k, 4, centres and radii) of `shape`, mass `kernel_mass_kg`, the plate height
`plate_z_m`, the auger's fitted flow `auger_flow_kg_s` and the parameters of its run (`params`).

Extension in time (REPLAY_RULE): the record is cycled; pass k (k = 0, 1, ...) inserts kernel i at
t_i + k duration_s, its state turned as a rigid body by an angle drawn uniformly from
[-turn_deg, turn_deg] about the vertical axis through the record's mean member position, then
shifted by a jitter drawn uniformly from a ball of radius jitter_m (one draw per kernel). The draws
of pass k depend on (seed, k) only, so a resumed run replays the same kernels. Pass 0 is turned as
well: the record is one realisation of the stream, every pass another.
"""
import json
from pathlib import Path

import numpy as np

REPLAY_RULE = ("the record cycled; each pass turned by a random angle in [-{turn:g}, {turn:g}] deg about the "
               "vertical through the stream's mean position, each kernel shifted by a random jitter of at most "
               "{jitter:g} mm; a kernel overlapping one already there by more than {tol:.0%} of a radius waits, held "
               "where it was due")
OVERLAP_TOL = 0.02      # a new sphere may overlap an existing one by this fraction of the smaller radius
KEYS = ("t_s", "members", "vel", "angvel", "ori", "template", "shape", "kernel_mass_kg", "duration_s",
        "plate_z_m", "auger_flow_kg_s", "params")


def save(path, t, members, vel, angvel, ori, template, shape, kernel_mass, duration, plate_z, auger_flow, params):
    """Write a stream record to `path` (.npz, atomic); arguments as the module doc's keys."""
    path = Path(path)
    tmp = path.with_name(path.stem + ".tmp.npz")
    np.savez_compressed(tmp, t_s=np.asarray(t, float), members=np.asarray(members, float).reshape(len(t), -1, 3),
                        vel=np.asarray(vel, float).reshape(-1, 3), angvel=np.asarray(angvel, float).reshape(-1, 3),
                        ori=np.asarray(ori, float).reshape(-1, 4), template=np.asarray(template, float),
                        shape=int(shape), kernel_mass_kg=float(kernel_mass), duration_s=float(duration),
                        plate_z_m=float(plate_z), auger_flow_kg_s=float(auger_flow), params=json.dumps(params))
    tmp.replace(path)


def load(path):
    """The record of `path` as a dict (module doc's keys; params parsed). ValueError naming what is wrong."""
    try:
        with np.load(path) as data:
            missing = [k for k in KEYS if k not in data.files]
            if missing:
                raise ValueError(f"{path}: not a stream record (missing {', '.join(missing)})")
            rec = {k: data[k] for k in KEYS}
    except (OSError, EOFError) as e:
        raise ValueError(f"{path}: not a readable .npz ({e})") from None
    for k in ("shape", "kernel_mass_kg", "duration_s", "plate_z_m", "auger_flow_kg_s"):
        rec[k] = rec[k].item()
    rec["params"] = json.loads(str(rec["params"]))
    if len(rec["t_s"]) == 0 or rec["duration_s"] <= 0:
        raise ValueError(f"{path}: an empty stream record")
    return rec


def rate(rec):
    """Mass flow of the record [kg/s]: its kernels' mass over its duration."""
    return len(rec["t_s"]) * rec["kernel_mass_kg"] / rec["duration_s"]


def mismatch(rec, template, density):
    """[(what, record's value, run's value)] where the record's kernels are not the run's: the
    clump template (k, 4) [m] and the particle density [kg/m3]."""
    bad = []
    if rec["template"].shape != np.shape(template) or not np.allclose(rec["template"], template, rtol=0, atol=1e-9):
        bad.append(("template", rec["template"].tolist(), np.asarray(template).tolist()))
    if rec["params"].get("density_kg_m3") != density:
        bad.append(("density_kg_m3", rec["params"].get("density_kg_m3"), density))
    return bad


def _turn(phi):
    """3x3 rotation by phi [rad] about +z."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _quat_mul(a, b):
    """Hamilton products of (w, x, y, z) quaternions a (4,) and b (n, 4)."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b.T
    return np.column_stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def replay_pass(rec, k, seed, turn_deg, jitter_m):
    """The kernels of pass `k` (REPLAY_RULE) as a dict of arrays: t_s (replay time [s]), members, vel,
    angvel, ori; and the pass's angle `turn_rad`."""
    rng = np.random.default_rng([int(seed), int(k)])
    phi = np.radians(turn_deg) * rng.uniform(-1.0, 1.0)
    n = len(rec["t_s"])
    d = rng.normal(size=(n, 3))
    d *= (jitter_m * rng.random(n) ** (1 / 3) / np.linalg.norm(d, axis=1))[:, None]     # uniform in the ball
    rot = _turn(phi)
    axis = np.append(rec["members"][:, :, :2].reshape(-1, 2).mean(axis=0), 0.0)
    members = (rec["members"] - axis) @ rot.T + axis + d[:, None, :]
    q = np.array([np.cos(phi / 2), 0.0, 0.0, np.sin(phi / 2)])
    return {"t_s": rec["t_s"] + k * rec["duration_s"], "members": members, "vel": rec["vel"] @ rot.T,
            "angvel": rec["angvel"] @ rot.T, "ori": _quat_mul(q, rec["ori"]), "turn_rad": float(phi)}


def overlapping(new_c, new_r, old_c, old_r, tol=OVERLAP_TOL):
    """Does any sphere (new_c (k, 3), new_r (k,)) overlap one of (old_c (m, 3), old_r (m,)) by more
    than `tol` of the smaller radius?"""
    if len(old_r) == 0:
        return False
    d = np.linalg.norm(new_c[:, None, :] - old_c[None, :, :], axis=2)
    reach = new_r[:, None] + old_r[None, :] - tol * np.minimum(new_r[:, None], old_r[None, :])
    return bool((d < reach).any())


def ballistic(members, radii, vel, angvel, dt, g):
    """Member centres (k, 3) and velocity `dt` [s] later in free flight under gravity g [m/s2] along -z:
    the kernel turns at `angvel` [rad/s] about its centre of mass (the r^3-weighted member centre)."""
    com = np.average(members, axis=0, weights=np.asarray(radii, float) ** 3)
    w = np.asarray(angvel, float) * dt
    angle = np.linalg.norm(w)
    rel = members - com
    if angle > 0:
        u = w / angle
        rel = (rel * np.cos(angle) + np.cross(u, rel) * np.sin(angle)
               + np.outer(rel @ u, u) * (1 - np.cos(angle)))
    drop = np.array([0.0, 0.0, 0.5 * g * dt * dt])
    return com + vel * dt - drop + rel, vel - np.array([0.0, 0.0, g * dt])
