"""Corn kernel clump templates and their mass properties (plain numpy, no YADE).

Template axes: z = kernel height (crown at +z, tip at -z), x = width,
y = depth. Layouts (config/study.toml [clumps.*]) follow the paper's radii:

* 1 sphere, r 4.0 mm: the geometric-mean diameter 8.0 mm of T1.
* 2 spheres, r 4.0 (bottom) and 2.54 (top): centre distance 6.03 mm so the
  height is T1's 12.57 mm (height / width 1.57 vs T1's 1.59).
* 5 spheres: crown sphere r 2.84; two middle spheres r 2.7 side by side whose
  outer extent is T1's large width 7.99 mm; two bottom spheres r 2.54 on the
  axis whose diameter 5.08 mm is T1's small width 5.07 mm; height 12.57 mm.
* 13 spheres: crown sphere r 2.5 (its diameter 5.0 mm is T1's large depth
  4.89 mm) and six rows of two r 2.0 spheres tapering from the large width
  7.99 mm to the small width 5.07 mm at the tip; height 12.57 mm.

Overlapping spheres are counted once: volume, centre of mass and inertia are
integrated on a voxel grid over the union (YADE's own clump routine sums the
spheres and so overcounts the overlaps unless it is given a discretization).
"""
import numpy as np


def template(cfg, shape):
    """(n, 4) array of sphere centres and radii [m] of clump template `shape`."""
    return np.asarray(cfg["clumps"][str(shape)]["spheres_mm"], dtype=float) * 1e-3


def inside(spheres, pts):
    """Boolean mask of the points (m, 3) lying in the union of `spheres`."""
    mask = np.zeros(len(pts), dtype=bool)
    for x, y, z, r in spheres:
        mask |= ((pts - (x, y, z)) ** 2).sum(axis=1) <= r * r
    return mask


def mass_properties(spheres, density, cell=4e-5):
    """Volume [m3], mass [kg], centre of mass [m], inertia tensor about the
    centre of mass [kg m2] and principal moments [kg m2] of the sphere union.

    Midpoint rule on cubic cells of edge `cell` [m], swept one z-slab at a time.
    """
    spheres = np.asarray(spheres, dtype=float)
    lo = (spheres[:, :3] - spheres[:, 3:]).min(axis=0)
    hi = (spheres[:, :3] + spheres[:, 3:]).max(axis=0)
    n = np.ceil((hi - lo) / cell).astype(int)
    ax = [lo[i] + (np.arange(n[i]) + 0.5) * cell for i in range(3)]
    gx, gy = np.meshgrid(ax[0], ax[1], indexing="ij")
    gx, gy = gx.ravel(), gy.ravel()
    m0, m1, m2 = 0.0, np.zeros(3), np.zeros((3, 3))
    for z in ax[2]:
        pts = np.column_stack([gx, gy, np.full_like(gx, z)])
        p = pts[inside(spheres, pts)]
        m0 += len(p)
        m1 += p.sum(axis=0)
        m2 += p.T @ p
    dv = cell ** 3
    volume = m0 * dv
    com = m1 / m0
    second = m2 / m0 - np.outer(com, com)          # covariance of the solid per unit volume
    inertia = density * volume * (np.trace(second) * np.eye(3) - second)
    return {"volume_m3": volume, "mass_kg": density * volume, "com_m": com,
            "inertia_kg_m2": inertia, "principal_inertia_kg_m2": np.sort(np.linalg.eigvalsh(inertia))}


def naive_volume(spheres):
    """Sum of the sphere volumes [m3]: what a clump routine that ignores overlaps counts."""
    return float(sum(4.0 / 3.0 * np.pi * r ** 3 for r in np.asarray(spheres)[:, 3]))


def bounding_dims_mm(spheres):
    """Kernel height (z), width (x) and depth (y) of the template [mm]."""
    s = np.asarray(spheres, dtype=float)
    ext = (s[:, :3] + s[:, 3:]).max(axis=0) - (s[:, :3] - s[:, 3:]).min(axis=0)
    return {"height_mm": ext[2] * 1e3, "width_mm": ext[0] * 1e3, "depth_mm": ext[1] * 1e3}


def describe(cfg, shape, density=None):
    """Summary of one template for `./study clumps` (units in the keys)."""
    s = template(cfg, shape)
    rho = cfg["materials"]["corn"]["density_kg_m3"] if density is None else density
    mp = mass_properties(s, rho)
    k = cfg["kernel"]
    return {"shape": int(shape), "n_spheres": len(s), "radii_mm": sorted({round(r * 1e3, 3) for r in s[:, 3]}),
            "volume_m3": mp["volume_m3"], "volume_sum_of_spheres_m3": naive_volume(s),
            "density_kg_m3": rho, "mass_kg": mp["mass_kg"],
            "principal_inertia_kg_m2": mp["principal_inertia_kg_m2"].tolist(),
            "dims_mm": bounding_dims_mm(s),
            "table1_mm": {"height_mm": k["height_mm"][0], "large_width_mm": k["large_width_mm"][0],
                          "small_width_mm": k["small_width_mm"][0], "large_depth_mm": k["large_depth_mm"][0],
                          "small_depth_mm": k["small_depth_mm"][0]},
            "table1_mass_kg": k["mass_g"][0] * 1e-3}
