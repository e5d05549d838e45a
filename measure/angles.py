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
  flank_too_short flags a fit on too few sloping cells (bucket_angle doc).
- Flank extent (diagnostics only, they never change an angle): flank_cells =
  the flank's sloping cells (between the top and toe margins: the fitted cells
  of method 'flank', fewer than 3 otherwise); flank_len_kernels = their total
  width / kernel_d. A drained profile (fewer than 2 non-empty cells) is never
  "too short": angle 0 is its result. Method 'flat' alone is not drained: on a
  flat top the crest may be the last cell, leaving a flank of one cell.
- heap_angles (anchor test): side-view silhouette (surface.silhouette over
  the plate's whole width, as a side camera sees it) along each side
  direction from the tube wall to the plate edge, one flank fit per side;
  floor = plate top. heap_saturation flags a material-limited heap (a flat
  top reaching the plate edge instead of a heap: the angle then reads the top).
- pile_angle (auger pile): ring profile (surface.radial_surface) around the
  volume-weighted (= mass-weighted, one density) xy centroid; a heap's margins are
  PILE_TOE_M, so its flank ends above the single layer of kernels lying flat around it; base radius =
  where the fitted flank meets the floor (the grain's extent for a flat pile). Heights read the highest point of
  each cell, so the fitted line sits up to half a cell outward (base radius).
- pile_silhouette (the replayed auger pile, Table 4): the angle as a side camera sees it. Origin = the
  apex (xy of the highest sphere top); per side direction (+x, +y, -x, -y: two cameras, each seeing
  two flanks) the silhouette = the highest point over all spheres at each distance s from the apex
  (surface.silhouette with no lateral band), cells from the apex to the grain's extent; one flank fit
  per side with pile_angle's margins; angle = the mean of the sides. A side's flank counts as a
  heap's when it was fitted as a flank and the fitted line drops by at least min_drop_kernels kernel
  lengths over its fitted cells (a layer a few kernels thick spreads far but drops little); the pile is
  a heap when every side's flank counts.
"""
import numpy as np

from measure import surface

KERNEL_DIAMETER_M = 8e-3                          # §DEM corn particle definition
PILE_TOE_M = 1.25 * KERNEL_DIAMETER_M              # [m] margins of a heap (crest >= 3 x this): its flank ends above the
                                                  # one layer of kernels lying flat around it, which reads one kernel
                                                  # diameter high, so a toe at exactly that height moved a 1.5 kg
                                                  # heap's angle by 2 deg for a 0.03 mm shift of the floor (stop 17)
LAB_TUBE_RADIUS_M = 15.7e-3 / 2                   # §Anchor-lifted AOR test: anchor tube
SIDES = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))


def slope_angle(s, h, exclude_top=KERNEL_DIAMETER_M, exclude_toe=KERNEL_DIAMETER_M):
    """Fit the sloping part of h(s) [m]; return dict(angle_deg, slope, intercept, r2, used, sloping, method).

    used: bool mask of the fitted cells; sloping: mask of the cells between the margins (= used
    for method 'flank'); method: 'flank', 'all_cells' or 'flat' (module doc).
    """
    s, h = np.asarray(s, float), np.asarray(h, float)
    sloping = (h < h.max() - exclude_top) & (h > exclude_toe)
    used, method = sloping, "flank"
    if used.sum() < 3:
        used, method = h > 0, "all_cells"
    if used.sum() < 2:
        return dict(angle_deg=0.0, slope=0.0, intercept=float(h.mean()), r2=0.0, used=used, sloping=sloping,
                    method="flat")
    slope, intercept = np.polyfit(s[used], h[used], 1)
    resid = h[used] - (slope * s[used] + intercept)
    ss_tot = np.sum((h[used] - h[used].mean()) ** 2)
    level = ss_tot <= 1e-12 * np.sum(h[used] ** 2)                       # level cells: nothing to explain
    r2 = 0.0 if level else 1.0 - np.sum(resid ** 2) / ss_tot
    return dict(angle_deg=float(np.degrees(np.arctan(abs(slope)))), slope=float(slope),
                intercept=float(intercept), r2=float(r2), used=used, sloping=sloping, method=method)


def _flank_fit(s, h, margin=None):
    """slope_angle over the flank (see module doc), with top and toe margins `margin` [m] (None: one
    kernel diameter, or a quarter of the crest if less); the dict also holds the profile s, h [m]."""
    h = np.asarray(h, float)
    margin = min(KERNEL_DIAMETER_M, 0.25 * h.max()) if margin is None else margin
    crest = int(np.argmax(h))
    toe = np.flatnonzero(h[crest:] <= margin)
    flank = np.zeros(h.size, bool)
    flank[crest:crest + toe[0] if toe.size else h.size] = True
    return dict(slope_angle(s, np.where(flank, h, 0.0), margin, margin), s=np.asarray(s, float), h=h)


def _drained(fit):
    """True when the whole profile of a _flank_fit dict has fewer than 2 non-empty cells (module doc)."""
    return np.count_nonzero(fit["h"]) < 2


def _flank_extent(fit, kernel_d, min_cells, min_kernels):
    """dict(flank_cells, flank_len_kernels, flank_too_short) of a _flank_fit dict (module doc).

    Too short: not drained, and fewer than min_cells sloping cells or shorter than min_kernels kernel
    diameters kernel_d [m].
    """
    cells = int(fit["sloping"].sum())
    width = fit["s"][1] - fit["s"][0] if cells else 0.0         # a sloping cell implies >= 2 cells
    kernels = float(cells * width / kernel_d)
    short = not _drained(fit) and (cells < min_cells or kernels < min_kernels)
    return dict(flank_cells=cells, flank_len_kernels=kernels, flank_too_short=bool(short))


def _plateau_cells(fit):
    """Cells wholly on the wall side of the knee of a bucket fit (module doc)."""
    if fit["slope"] == 0.0:                      # drained or flat: no slope, so no plateau above one
        return 0
    x_knee = (fit["h"].max() - fit["intercept"]) / fit["slope"]
    half_cell = 0.5 * (fit["s"][1] - fit["s"][0])
    return int(np.sum(fit["s"] + half_cell < x_knee))


def bucket_angle(x, h, x_gate, kernel_d=KERNEL_DIAMETER_M, min_flank_cells=4, min_flank_kernels=2.0):
    """Bucket AOR from cell centres x [m] (back wall -> gate at x_gate) and heights h [m].

    Returns the slope_angle dict (+ s, h: the cells inside the bucket), plateau_cells, flank_cells,
    flank_len_kernels (in kernel diameters kernel_d [m]) and flank_too_short: the flank has fewer than
    min_flank_cells sloping cells or spans less than min_flank_kernels kernel diameters (module doc);
    reason: why it is too short (None if not). The angle does not depend on these keywords.
    """
    x, h = np.asarray(x, float), np.asarray(h, float)
    inside = x <= x_gate
    fit = _flank_fit(x[inside], h[inside])
    flank = _flank_extent(fit, kernel_d, min_flank_cells, min_flank_kernels)
    reason = (f"sloping cells: {flank['flank_cells']} ({flank['flank_len_kernels']:.1f} kernel diameters); "
              f"needs >= {min_flank_cells} cells and >= {min_flank_kernels:g} kernel diameters"
              if flank["flank_too_short"] else None)
    return dict(fit, plateau_cells=_plateau_cells(fit), **flank, reason=reason)


def _edges(start, stop, cell):
    """Cell edges from start in steps of cell, the last not beyond stop [m]."""
    n = int(np.floor((stop - start) / cell + 1e-9))
    return start + cell * np.arange(n + 1)


def _centres(edges):
    """Cell centres [m]."""
    return 0.5 * (edges[:-1] + edges[1:])


def heap_saturation(fits, kernel_d=KERNEL_DIAMETER_M, fill_height_m=None, edge_frac=0.6, min_flank_cells=4,
                    min_flank_kernels=1.0, min_sides=2, fill_frac=0.9, flat_frac=0.5):
    """Is the heap material-limited, i.e. its angle read on a flat top rather than a flank?

    fits: heap_angles' flank fits, one per side (cells tube -> plate edge, heights above the floor [m]);
    apex = the highest cell of all sides [m]. On a heap whose apex reached fill_frac of fill_height_m
    (any apex when fill_height_m is None), a side reads a flat top reaching the plate edge when either
    its outermost cell stands at >= edge_frac of the apex and it is not drained (module doc), or its
    flank is too short (fewer than min_flank_cells sloping cells or shorter than min_flank_kernels
    kernel diameters kernel_d [m], module doc). Saturated when
      (1) at least min_sides sides read a flat top reaching the plate edge, or
      (2) fill_height_m [m] is given (the material available: the depth of fill above the rim top
          before the lift, on the datum of the heights), the apex is >= fill_frac of it and the top
          (non-empty cells within kernel_d / 2 of the apex) covers >= flat_frac of all sides' cells.
    Returns dict(apex_height_m, top_flat_frac, saturated, saturation_reason (None if not saturated))
    and per side: flank_cells, flank_len_kernels, edge_height_frac (outermost cell / apex), flat_top_sides.
    """
    apex = max(float(f["h"].max()) for f in fits)
    flanks = [_flank_extent(f, kernel_d, min_flank_cells, min_flank_kernels) for f in fits]
    edge = [float(f["h"][-1]) / apex if apex > 0 else 0.0 for f in fits]
    # a side reads a flat top only on a heap that used the material it had (or when that is unknown): a low
    # heap on a small plate has few sloping cells, and its toe stands high on the grain the rim holds back,
    # without being limited by its material
    used_up = fill_height_m is None or apex >= fill_frac * fill_height_m
    flat = [used_up and (fl["flank_too_short"] or (e >= edge_frac and not _drained(f)))
            for f, fl, e in zip(fits, flanks, edge)]
    h = np.concatenate([f["h"] for f in fits])
    top_flat = float(np.mean((h > 0) & (h >= apex - 0.5 * kernel_d)))
    reasons = []
    if sum(flat) >= min_sides:
        on = np.flatnonzero(flat)
        reasons.append(f"flat top reaches the plate edge on {on.size} of {len(fits)} sides (edge height "
                       f"{np.mean(np.take(edge, on)):.0%} of apex, "
                       f"{np.mean([flanks[i]['flank_cells'] for i in on]):.1f} sloping cells)")
    if fill_height_m is not None and apex >= fill_frac * fill_height_m and top_flat >= flat_frac:
        reasons.append(f"apex at {apex / fill_height_m:.0%} of the fill height with the top flat over "
                       f"{top_flat:.0%} of the span")
    return dict(apex_height_m=apex, flank_cells=[fl["flank_cells"] for fl in flanks],
                flank_len_kernels=[fl["flank_len_kernels"] for fl in flanks], edge_height_frac=edge,
                flat_top_sides=flat, top_flat_frac=top_flat, saturated=bool(reasons),
                saturation_reason="; ".join(reasons) or None)


def heap_angles(centers, radii, center_xy, half_side, directions=SIDES, floor=0.0,
                tube_radius=LAB_TUBE_RADIUS_M, cell=2.5e-3, kernel_d=KERNEL_DIAMETER_M, fill_height_m=None,
                **criteria):
    """Anchor AOR per side of a square plate (side 2 * half_side [m], top at floor [m]).

    Returns dict(angles_deg: one per direction, mean_deg, fits: flank fit dicts) and the keys of
    heap_saturation(fits, kernel_d, fill_height_m, **criteria) (criteria: its threshold keywords).
    """
    edges = _edges(tube_radius, half_side, cell)
    fits = [_flank_fit(_centres(edges), surface.silhouette(centers, radii, center_xy, d, edges, floor,
                                                           half_width=half_side))
            for d in directions]
    angles = [f["angle_deg"] for f in fits]
    return dict(angles_deg=angles, mean_deg=float(np.mean(angles)), fits=fits,
                **heap_saturation(fits, kernel_d, fill_height_m, **criteria))


def pile_angle(centers, radii, axis_xy=None, floor=0.0, cell=5e-3):
    """Auger pile AOR on a flat plate at floor [m]; axis_xy None = mass-weighted xy centroid.

    Returns dict(angle_deg, height_m, base_radius_m, fit).
    """
    c, r = np.asarray(centers, float), np.asarray(radii, float)
    if axis_xy is None:
        axis_xy = np.average(c[:, :2], axis=0, weights=r ** 3)
    extent = np.max(np.hypot(*(c[:, :2] - axis_xy).T) + r)
    edges = _edges(0.0, extent + cell, cell)
    h = surface.radial_surface(c, r, axis_xy, edges, floor)
    fit = _flank_fit(_centres(edges), h, _pile_margin(h))
    base = -fit["intercept"] / fit["slope"] if fit["slope"] < 0 else extent     # flat: the grain's extent
    return dict(angle_deg=fit["angle_deg"], height_m=float(fit["h"].max()), base_radius_m=float(base), fit=fit)


def _pile_margin(h):
    """Top and toe margins [m] of a pile profile h [m]: PILE_TOE_M for a heap (crest >= 3 x it), else None
    (_flank_fit's default)."""
    return PILE_TOE_M if np.max(h) >= 3 * PILE_TOE_M else None


def pile_silhouette(centers, radii, floor=0.0, kernel_len=KERNEL_DIAMETER_M, cell=5e-3, directions=SIDES,
                    min_drop_kernels=2.0):
    """Pile AOR [deg] from the side silhouettes (module doc) of spheres (centres [m], radii [m]) on a
    plate at floor [m]; kernel_len: the kernel's length [m] (heap rule).

    Returns dict(mean_deg, angles_deg, apex_xy, height_m, drop_kernels, span_kernels (fitted horizontal
    extent), heap_sides, heap, methods, fits) with one entry per direction.
    """
    c, r = np.asarray(centers, float), np.asarray(radii, float)
    top = int(np.argmax(c[:, 2] + r))
    apex = c[top, :2]
    fits, drops, spans = [], [], []
    for d in directions:
        s = (c[:, :2] - apex) @ np.asarray(d, float)
        edges = _edges(0.0, max(float(np.max(s + r)), cell) + cell, cell)
        h = surface.silhouette(c, r, apex, d, edges, floor)
        fit = _flank_fit(_centres(edges), h, _pile_margin(h))
        width = float(fit["used"].sum()) * cell
        fits.append(fit)
        spans.append(width / kernel_len)
        drops.append(abs(fit["slope"]) * width / kernel_len)
    heap = [f["method"] == "flank" and dk >= min_drop_kernels for f, dk in zip(fits, drops)]
    angles = [f["angle_deg"] for f in fits]
    return dict(mean_deg=float(np.mean(angles)), angles_deg=angles, apex_xy=apex.tolist(),
                height_m=float(c[top, 2] + r[top] - floor), drop_kernels=drops, span_kernels=spans,
                heap_sides=heap, heap=bool(all(heap)), methods=[f["method"] for f in fits], fits=fits)
