"""Angles of repose [deg] from height profiles (numpy only; lengths in metres).

- slope_angle: least-squares line h = slope * s + intercept over the sloping
  cells only: cells of the plateau/cap (h >= max(h) - exclude_top) and of the
  toe (h <= exclude_toe) are left out; angle = atan(|slope|). Both margins
  default to one kernel diameter (8 mm); for a small pile (a scaled-down rig)
  they shrink to a quarter of its height, so a few cells remain to fit.
  Fewer than 3 cells left: all non-empty cells are fitted (method
  'all_cells'); fewer than 2 non-empty cells (the grain has all run off):
  angle 0 (method 'flat'). A drained rig is a result, not an error.
- Flank (bucket, heap, pile): the cells from the crest (highest cell) in the
  direction of increasing s up to the first cell at or below the toe height;
  other cells count as empty. This drops grain on the far side of a crest
  (e.g. a heap that does not reach the tube) and stray kernels beyond the toe.
- bucket_angle: flank of the profile along the bucket (x from the back wall,
  gate at x_gate; cells past the gate ignored). A plateau left by the back
  wall when the slope meets the top of the fill is excluded by the top
  margin; plateau_cells counts the cells lying wholly on the wall side of the
  knee, where the fitted slope reaches the crest height (0 for a plain slope).
- heap_angles (anchor test): side-view silhouette (surface.silhouette over
  the plate's whole width, as a side camera sees it) along each side
  direction from the tube wall to the plate edge, one flank fit per side;
  floor = plate top.
- pile_angle (auger pile): ring profile (surface.radial_surface) around the
  volume-weighted (= mass-weighted, one density) xy centroid; base radius =
  where the fitted flank meets the floor (the grain's extent for a flat pile). Heights read the highest point of
  each cell, so the fitted line sits up to half a cell outward (base radius).
"""
import numpy as np

from postproc import surface

KERNEL_DIAMETER_M = 8e-3                          # §DEM corn particle definition
LAB_TUBE_RADIUS_M = 15.7e-3 / 2                   # §Anchor-lifted AOR test: anchor tube
SIDES = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))


def slope_angle(s, h, exclude_top=KERNEL_DIAMETER_M, exclude_toe=KERNEL_DIAMETER_M):
    """Fit the sloping part of h(s) [m]; return dict(angle_deg, slope, intercept, r2, used, method).

    used: bool mask of the fitted cells; method: 'flank', 'all_cells' or 'flat' (module doc).
    """
    s, h = np.asarray(s, float), np.asarray(h, float)
    used, method = (h < h.max() - exclude_top) & (h > exclude_toe), "flank"
    if used.sum() < 3:
        used, method = h > 0, "all_cells"
    if used.sum() < 2:
        return dict(angle_deg=0.0, slope=0.0, intercept=float(h.mean()), r2=0.0, used=used, method="flat")
    slope, intercept = np.polyfit(s[used], h[used], 1)
    resid = h[used] - (slope * s[used] + intercept)
    r2 = 1.0 - np.sum(resid ** 2) / np.sum((h[used] - h[used].mean()) ** 2)
    return dict(angle_deg=float(np.degrees(np.arctan(abs(slope)))), slope=float(slope),
                intercept=float(intercept), r2=float(r2), used=used, method=method)


def _flank_fit(s, h):
    """slope_angle over the flank (see module doc); the dict also holds the profile s, h [m]."""
    h = np.asarray(h, float)
    margin = min(KERNEL_DIAMETER_M, 0.25 * h.max())
    crest = int(np.argmax(h))
    toe = np.flatnonzero(h[crest:] <= margin)
    flank = np.zeros(h.size, bool)
    flank[crest:crest + toe[0] if toe.size else h.size] = True
    return dict(slope_angle(s, np.where(flank, h, 0.0), margin, margin), s=np.asarray(s, float), h=h)


def bucket_angle(x, h, x_gate):
    """Bucket AOR from cell centres x [m] (back wall -> gate at x_gate) and heights h [m].

    Returns the slope_angle dict (+ s, h: the cells inside the bucket) and plateau_cells.
    """
    x, h = np.asarray(x, float), np.asarray(h, float)
    inside = x <= x_gate
    fit = _flank_fit(x[inside], h[inside])
    if fit["slope"] == 0.0:                      # drained or flat: no slope, so no plateau above one
        return dict(fit, plateau_cells=0)
    x_knee = (fit["h"].max() - fit["intercept"]) / fit["slope"]
    half_cell = 0.5 * (fit["s"][1] - fit["s"][0])
    return dict(fit, plateau_cells=int(np.sum(fit["s"] + half_cell < x_knee)))


def _edges(start, stop, cell):
    """Cell edges from start in steps of cell, the last not beyond stop [m]."""
    n = int(np.floor((stop - start) / cell + 1e-9))
    return start + cell * np.arange(n + 1)


def _centres(edges):
    """Cell centres [m]."""
    return 0.5 * (edges[:-1] + edges[1:])


def heap_angles(centers, radii, center_xy, half_side, directions=SIDES, floor=0.0,
                tube_radius=LAB_TUBE_RADIUS_M, cell=2.5e-3):
    """Anchor AOR per side of a square plate (side 2 * half_side [m], top at floor [m]).

    Returns dict(angles_deg: one per direction, mean_deg, fits: flank fit dicts).
    """
    edges = _edges(tube_radius, half_side, cell)
    fits = [_flank_fit(_centres(edges), surface.silhouette(centers, radii, center_xy, d, edges, floor,
                                                           half_width=half_side))
            for d in directions]
    angles = [f["angle_deg"] for f in fits]
    return dict(angles_deg=angles, mean_deg=float(np.mean(angles)), fits=fits)


def pile_angle(centers, radii, axis_xy=None, floor=0.0, cell=5e-3):
    """Auger pile AOR on a flat plate at floor [m]; axis_xy None = mass-weighted xy centroid.

    Returns dict(angle_deg, height_m, base_radius_m, fit).
    """
    c, r = np.asarray(centers, float), np.asarray(radii, float)
    if axis_xy is None:
        axis_xy = np.average(c[:, :2], axis=0, weights=r ** 3)
    extent = np.max(np.hypot(*(c[:, :2] - axis_xy).T) + r)
    edges = _edges(0.0, extent + cell, cell)
    fit = _flank_fit(_centres(edges), surface.radial_surface(c, r, axis_xy, edges, floor))
    base = -fit["intercept"] / fit["slope"] if fit["slope"] < 0 else extent     # flat: the grain's extent
    return dict(angle_deg=fit["angle_deg"], height_m=float(fit["h"].max()), base_radius_m=float(base), fit=fit)
