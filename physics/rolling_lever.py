"""The rolling lever of a clump template in two conventions (plain numpy, no YADE).

cdt (the project's default, yade_scripts/contact.py): the cap mu_r R Fn uses R = the radius of the
touching member sphere (corn-corn: the mean of the two members' radii). EDEM's standard rolling
friction uses R = the distance from the kernel's centre of mass to the contact point. For contact
points spread uniformly over the template's exposed surface, the two give the same mean cap when
mu_r(EDEM) = mu_r(cdt) x mean(member radius) / mean(centre-of-mass distance) (`edem_factor`).
"""
import numpy as np

from physics import clumps


def exposed_surface(spheres, n, seed=0):
    """Points [m] spread uniformly over the surface of the sphere union `spheres` ([x, y, z, r] rows
    [m]) and the radius [m] of the member each lies on: about `n` points drawn, each member its share
    by area, those inside another member dropped."""
    spheres = np.asarray(spheres, float)
    rng = np.random.default_rng(seed)
    area = spheres[:, 3] ** 2
    points, radii = [], []
    for k, (x, y, z, r) in enumerate(spheres):
        u = rng.normal(size=(max(1, round(n * area[k] / area.sum())), 3))
        p = (x, y, z) + r * u / np.linalg.norm(u, axis=1, keepdims=True)
        others = np.delete(spheres, k, axis=0)
        buried = np.zeros(len(p), bool)
        for ox, oy, oz, orad in others:
            buried |= ((p - (ox, oy, oz)) ** 2).sum(axis=1) < orad ** 2
        points.append(p[~buried])
        radii.append(np.full((~buried).sum(), r))
    return np.concatenate(points), np.concatenate(radii)


def edem_factor(spheres, n=20000, seed=0):
    """mean(member radius) / mean(distance from the centre of mass) over the exposed surface (module
    doc): the factor on a cdt rolling friction that gives EDEM's standard model the same mean cap."""
    com = clumps.mass_properties(spheres, 1.0, cell=np.asarray(spheres)[:, 3].min() / 25)["com_m"]
    points, radii = exposed_surface(spheres, n, seed)
    return float(radii.mean() / np.linalg.norm(points - com, axis=1).mean())
