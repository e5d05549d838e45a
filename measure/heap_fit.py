"""Anchor heap angles [deg] that use more of the heap than heap_angles' per-side flank fits (numpy only;
lengths in metres; heights above the floor = the rim top; issue 36 item 5, docs/multifidelity.md).

Both fit one cone with a shared apex to the whole heap. A cone of slope t whose apex stands at height H,
offset (x0, y0) from the tube axis, reads h = H - t |p - (x0, y0)| at a horizontal point p; to first
order in the offset h = H - t rho + u cos(phi) + v sin(phi) (rho, phi: polar coordinates about the tube
axis; u = t x0, v = t y0), linear in (H, t, u, v). angle = atan(t).

- cone_silhouettes: the four side silhouettes of heap_angles (cells tube -> plate edge, +x, +y, -x, -y),
  where the outline of the offset cone is exactly h = H - t s + o with o = u, v, -u, -v. Cells: each
  side's flank (its crest outward to its first cell at or below the toe margin, as heap_angles) above
  the toe margin, without heap_angles' top margin by default (top_margin = 0; None: heap_angles' own,
  which on the quick rig leaves out most of the heap).
- cone_surface: the top-surface map h(x, y) of the whole plate (surface.top_surface on square cells of
  side `cell`: the highest point over each cell) with the same cone; cells: h above the toe margin.
  Not a silhouette: a rough surface's outline reads the highest kernel at each distance, the map every
  cell's.
Both leave out the cells within `inner` (default one kernel diameter) of the tube wall: the dome of the
first kernel against the tube reads a flat cap there (on a cone of spheres it lowers the angle 1-2 deg).
Toe margin (both): heap_angles' margin, min(one kernel diameter, a quarter of the apex height).
Each also returns `parts_deg`: the 4 sides (or the 4 quadrants around +x, +y, -x, -y) fitted alone
with the same cells (h = H_k - t_k s), the within-run scatter of the estimator's pieces.
"""
import numpy as np

from measure import angles, surface


def _margin(apex):
    """heap_angles' top and toe margin [m] for a heap whose highest cell is apex [m]."""
    return min(angles.KERNEL_DIAMETER_M, 0.25 * apex)


def _flank_cells(h, toe, top):
    """Mask of a side's flank (crest outward to the first cell <= toe [m]) with toe < h < crest - top [m]."""
    crest = int(np.argmax(h))
    beyond = np.flatnonzero(h[crest:] <= toe)
    flank = np.zeros(h.size, bool)
    flank[crest:crest + beyond[0] if beyond.size else h.size] = True
    return flank & (h > toe) & ((h < h.max() - top) if top > 0 else True)


def _angle(slope):
    """Angle [deg] of a fitted slope dh/ds [-] (a rising slope reads 0: no heap)."""
    return float(np.degrees(np.arctan(max(-slope, 0.0))))


def _line_angle(s, h):
    """Angle [deg] of a straight-line fit h(s) [m]; nan on fewer than 2 distinct s."""
    if np.unique(s).size < 2:
        return float("nan")
    return _angle(np.polyfit(s, h, 1)[0])


def _cone(rho, h, cos_phi, sin_phi):
    """Least-squares (H, t, u, v) of h = H - t rho + u cos_phi + v sin_phi (module doc)."""
    A = np.column_stack([np.ones_like(rho), -rho, cos_phi, sin_phi])
    coef, *_ = np.linalg.lstsq(A, h, rcond=None)
    return coef


def _result(coef, rho, h, cos_phi, sin_phi, parts):
    """The dict both estimators return (their docs)."""
    H, t, u, v = (float(x) for x in coef)
    pred = H - t * rho + u * cos_phi + v * sin_phi
    offset = (u / t, v / t) if t > 0 else (0.0, 0.0)
    return dict(angle_deg=_angle(-t), slope=t, apex_height_m=H, apex_offset_m=offset, cells=int(h.size),
                rms_m=float(np.sqrt(np.mean((h - pred) ** 2))), parts_deg=parts)


def cone_silhouettes(centers, radii, half_side, floor=0.0, tube_radius=angles.LAB_TUBE_RADIUS_M, cell=2.5e-3,
                     top_margin=0.0, inner=angles.KERNEL_DIAMETER_M):
    """Shared-apex cone fit of the 4 side silhouettes (module doc) of spheres (centres [m], radii [m]) on the
    anchor plate (half side [m], rim top at floor [m], tube axis at x = y = 0); top_margin [m]: cells within it
    of a side's crest are left out (None: the toe margin, as heap_angles); inner [m]: module doc.

    Returns dict(angle_deg, slope (t), apex_height_m, apex_offset_m (x0, y0), cells, rms_m (fit residual),
    parts_deg: each side's own line fit on the same cells).
    """
    fits = angles.heap_angles(centers, radii, (0.0, 0.0), half_side, floor=floor, tube_radius=tube_radius,
                              cell=cell)["fits"]
    toe = _margin(max(float(f["h"].max()) for f in fits))
    s, h, cos_phi, sin_phi, parts = [], [], [], [], []
    for (dx, dy), f in zip(angles.SIDES, fits):
        used = _flank_cells(f["h"], toe, toe if top_margin is None else top_margin) & (f["s"] >= tube_radius + inner)
        s.append(f["s"][used])
        h.append(f["h"][used])
        cos_phi.append(np.full(used.sum(), dx))
        sin_phi.append(np.full(used.sum(), dy))
        parts.append(_line_angle(s[-1], h[-1]))
    args = [np.concatenate(a) for a in (s, h, cos_phi, sin_phi)]
    return _result(_cone(*args), *args, parts)


def surface_map(centers, radii, half_side, floor=0.0, cell=2.5e-3):
    """(x, y, h): cell centres [m] (n, n) and top-surface heights [m] above floor of the square plate of half
    side half_side [m] about x = y = 0 (surface.top_surface, one band of cells per row)."""
    n = int(np.floor(2 * half_side / cell + 1e-9))
    edges = -0.5 * n * cell + cell * np.arange(n + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    h = np.array([surface.top_surface(centers, radii, edges, (y0, y1), floor) for y0, y1 in zip(edges[:-1], edges[1:])])
    y, x = np.meshgrid(mid, mid, indexing="ij")
    return x, y, h


def cone_surface(centers, radii, half_side, floor=0.0, tube_radius=angles.LAB_TUBE_RADIUS_M, cell=2.5e-3,
                 inner=angles.KERNEL_DIAMETER_M):
    """Shared-apex cone fit of the top-surface map of the plate (module doc); arguments as cone_silhouettes.

    Returns cone_silhouettes' dict; parts_deg: the quadrants around +x, +y, -x, -y, each with its own line h(rho).
    """
    x, y, h = (a.ravel() for a in surface_map(centers, radii, half_side, floor, cell))
    rho = np.hypot(x, y)
    used = (rho >= tube_radius + inner) & (h > _margin(h.max()))
    rho, h, x, y = rho[used], h[used], x[used], y[used]
    cos_phi, sin_phi = x / rho, y / rho
    parts = []
    for dx, dy in angles.SIDES:
        q = dx * cos_phi + dy * sin_phi >= np.cos(np.pi / 4) - 1e-12
        parts.append(_line_angle(rho[q], h[q]))
    return _result(_cone(rho, h, cos_phi, sin_phi), rho, h, cos_phi, sin_phi, parts)
