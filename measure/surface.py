"""Free-surface height profiles of a bed of spheres (numpy only).

Input: sphere centres (n, 3) and radii (n,) in metres, z up; `floor` [m] is
the height of the surface the grain rests on. Output: heights [m] above the
floor, one per cell of a 1-D profile, >= 0.

Method (one core for all profiles): a cell is a patch of the horizontal
plane; a sphere of radius r whose centre is a horizontal distance g from the
patch (g = 0 if the centre lies above it) reaches over the patch if g < r,
and its highest point over the patch is z + sqrt(r^2 - g^2). The cell height
is the highest such point minus the floor, 0 where no sphere reaches (empty
cell). The patch is the product of an interval along the profile coordinate
v (x, distance along a line, or radius) and a lateral band; g^2 is the sum
of the squared gaps to each:
- top_surface: v = x, band = y_range (a strip of cells along a bucket);
- silhouette: v = distance s along a horizontal line, band = |lateral
  offset| <= half_width, or any lateral offset (the side-view outline a
  camera sees);
- radial_surface: v = distance from a vertical axis (rings; the gap to a
  ring is radial), optionally only spheres whose centre lies in a wedge.
"""
import numpy as np


def _gap(v, lo, hi):
    """Distance from v to the interval [lo, hi] (0 inside)."""
    return np.maximum(np.maximum(lo - v, v - hi), 0.0)


def _highest_top(v, lateral_gap, z, radii, edges, floor):
    """Core: height [m] above `floor` per cell [edges[i], edges[i+1]] of coordinate v.

    v, lateral_gap, z, radii: per sphere [m]; lateral_gap = distance from the
    centre to the lateral band (np.inf drops the sphere).
    """
    edges = np.asarray(edges, float)
    reach2 = np.asarray(radii, float) ** 2 - np.asarray(lateral_gap, float) ** 2
    keep = reach2 > 0
    order = np.argsort(v[keep])
    v, z, reach2 = v[keep][order], z[keep][order], reach2[keep][order]
    heights = np.zeros(edges.size - 1)
    if v.size == 0:
        return heights
    span = np.sqrt(reach2.max())                  # no sphere reaches farther along v
    first = np.searchsorted(v, edges[:-1] - span)
    last = np.searchsorted(v, edges[1:] + span, side="right")
    for i, (a, b) in enumerate(zip(first, last)):
        rem = reach2[a:b] - _gap(v[a:b], edges[i], edges[i + 1]) ** 2
        over = rem > 0
        if over.any():
            heights[i] = max(np.max(z[a:b][over] + np.sqrt(rem[over])) - floor, 0.0)
    return heights


def silhouette(centers, radii, origin_xy, direction_xy, s_edges, floor=0.0, half_width=None):
    """Heights [m] along a horizontal line, one per cell [s_edges[i], s_edges[i+1]] [m].

    s = distance from origin_xy along direction_xy (normalised here); only
    spheres with |lateral offset| <= half_width [m] count (None: all, the
    side-view silhouette).
    """
    c = np.asarray(centers, float)
    d = np.asarray(direction_xy, float)
    d = d / np.linalg.norm(d)
    rel = c[:, :2] - np.asarray(origin_xy, float)
    s = rel @ d
    t = rel @ np.array([-d[1], d[0]])
    lateral = np.zeros_like(t) if half_width is None else _gap(np.abs(t), 0.0, half_width)
    return _highest_top(s, lateral, c[:, 2], radii, s_edges, floor)


def top_surface(centers, radii, x_edges, y_range, floor=0.0):
    """Heights [m] per cell [x_edges[i], x_edges[i+1]] of the band y in y_range [m]."""
    y0, y1 = y_range
    return silhouette(centers, radii, (0.0, 0.5 * (y0 + y1)), (1.0, 0.0), x_edges, floor,
                      half_width=0.5 * (y1 - y0))


def radial_surface(centers, radii, axis_xy, r_edges, floor=0.0, sector=None):
    """Heights [m] per ring r_edges[i] <= distance from the vertical axis at axis_xy <= r_edges[i+1] [m].

    sector: None or (unit direction in xy, half-angle [rad]): only spheres whose
    centre lies within the half-angle of that direction count.
    """
    c = np.asarray(centers, float)
    rel = c[:, :2] - np.asarray(axis_xy, float)
    rho = np.hypot(rel[:, 0], rel[:, 1])
    lateral = np.zeros_like(rho)
    if sector is not None:
        direction, half_angle = sector
        inside = rel @ np.asarray(direction, float) >= rho * np.cos(half_angle)
        lateral[~inside] = np.inf
    return _highest_top(rho, lateral, c[:, 2], radii, r_edges, floor)
