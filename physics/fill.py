"""Loose initial placement of kernels (plain numpy, no YADE).

Kernels are placed by random sequential addition in a column above the rig
floor: uniformly random position and orientation, kept only if no member
sphere overlaps a kernel already placed or leaves the region. The column is
made tall enough (`column_factor` x fill height) that this dilute cloud can hold
the kernels; it then rains down under gravity in the rig (yade side), and the
excess above the fill height is struck off, as a lab bucket is levelled.
"""
import math

import numpy as np


def random_quaternions(rng, n):
    """(n, 4) uniformly random unit quaternions (w, x, y, z)."""
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def rotation_matrix(q):
    """3x3 rotation matrix of unit quaternion q = (w, x, y, z) (YADE's convention)."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def spatial_order(points, cell):
    """Indices that sort `points` (n, 3) [m] along a Z-order (Morton) curve of cubes of side `cell` [m]:
    points close in space come close in the order (a reloaded bed then has neighbours at nearby
    body ids, which keeps YADE's contact loop in cache)."""
    g = np.floor((points - points.min(axis=0)) / cell).astype(np.int64)
    code = np.zeros(len(points), np.int64)
    for bit in range(21):
        for axis in range(3):
            code |= ((g[:, axis] >> bit) & 1) << (3 * bit + axis)
    return np.argsort(code, kind="stable")


def kernel_count(fill_volume, clump_volume, packing_fraction=0.6, margin=1.1):
    """Kernels to insert so that the settled bed overfills `fill_volume` [m3] by `margin`."""
    return int(math.ceil(fill_volume * packing_fraction * margin / clump_volume))


class _Grid:
    """Uniform hash grid of placed sphere centres for overlap queries."""

    def __init__(self, cell):
        self.cell, self.cells = cell, {}

    def _key(self, p):
        return tuple(np.floor(p / self.cell).astype(int))

    def neighbours(self, pts):
        """Placed spheres (centres, radii) in the 27 cells around each point."""
        keys = {(kx + dx, ky + dy, kz + dz) for kx, ky, kz in map(self._key, pts)
                for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)}
        found = [self.cells[k] for k in keys if k in self.cells]
        if not found:
            return np.empty((0, 3)), np.empty(0)
        return np.vstack([f[0] for f in found]), np.concatenate([f[1] for f in found])

    def add(self, pts, radii):
        for p, r in zip(pts, radii):
            c, rr = self.cells.get(self._key(p), (np.empty((0, 3)), np.empty(0)))
            self.cells[self._key(p)] = (np.vstack([c, p]), np.append(rr, r))


def place(template, inside, lo, hi, n, rng, existing=None, max_misses=2000):
    """Random sequential addition of up to `n` kernels.

    template: (k, 4) member centres and radii [m] relative to the kernel origin.
    inside(points, radii) -> bool: every member sphere lies within the rig region.
    lo, hi: corners of the box the kernel origins are drawn from [m].
    existing: (centres (m, 3), radii (m,)) of spheres already there, to avoid.
    Returns (positions (m, 3), quaternions (m, 4)); m < n when `max_misses`
    draws in a row found no room (the region is full).
    """
    t = np.asarray(template, float)
    grid = _Grid(2 * t[:, 3].max())
    if existing is not None:
        grid.add(*existing)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pos, quats, misses = [], [], 0
    while len(pos) < n and misses < max_misses:
        misses += 1
        q = random_quaternions(rng, 1)[0]
        c = lo + rng.random(3) * (hi - lo)
        pts = c + t[:, :3] @ rotation_matrix(q).T
        if not inside(pts, t[:, 3]):
            continue
        nc, nr = grid.neighbours(pts)
        if len(nr):
            d = np.linalg.norm(pts[:, None, :] - nc[None, :, :], axis=2)
            if (d < t[:, 3][:, None] + nr[None, :]).any():
                continue
        grid.add(pts, t[:, 3])
        misses = 0
        pos.append(c)
        quats.append(q)
    return np.array(pos).reshape(-1, 3), np.array(quats).reshape(-1, 4)
