"""Clump templates: mass properties of overlapping spheres against independent
integrations, and sizes against Table 1."""
import math

import numpy as np
import pytest

from core import config
from physics import clumps

CFG = config.load()
RHO = CFG["materials"]["corn"]["density_kg_m3"]


def lens_volume(R, r, d):
    """Exact volume of the intersection of two spheres (radii R, r, centre distance d)."""
    return math.pi * (R + r - d) ** 2 * (d * d + 2 * d * r - 3 * r * r + 2 * d * R + 6 * r * R - 3 * R * R) / (12 * d)


def monte_carlo(spheres, n=600_000, seed=3):
    """Volume and principal inertia of the union by uniform sampling of the bounding box."""
    rng = np.random.default_rng(seed)
    s = np.asarray(spheres)
    lo, hi = (s[:, :3] - s[:, 3:]).min(0), (s[:, :3] + s[:, 3:]).max(0)
    pts = lo + rng.random((n, 3)) * (hi - lo)
    p = pts[clumps.inside(s, pts)]
    vol = np.prod(hi - lo) * len(p) / n
    c = p - p.mean(0)
    cov = c.T @ c / len(p)
    inertia = RHO * vol * (np.trace(cov) * np.eye(3) - cov)
    return vol, np.sort(np.linalg.eigvalsh(inertia))


def test_single_sphere_is_exact():
    r = 4e-3
    mp = clumps.mass_properties([[0, 0, 0, r]], RHO)
    v = 4 / 3 * math.pi * r ** 3
    assert mp["volume_m3"] == pytest.approx(v, rel=2e-3)
    assert mp["principal_inertia_kg_m2"] == pytest.approx([0.4 * RHO * v * r * r] * 3, rel=5e-3)


def test_two_sphere_overlap_counted_once():
    s = clumps.template(CFG, 2)
    (R, r), d = s[:, 3], np.linalg.norm(s[0, :3] - s[1, :3])
    exact = 4 / 3 * math.pi * (R ** 3 + r ** 3) - lens_volume(R, r, d)
    mp = clumps.mass_properties(s, RHO)
    assert mp["volume_m3"] == pytest.approx(exact, rel=2e-3)
    assert clumps.naive_volume(s) > exact          # the overcount a naive sum would make


@pytest.mark.parametrize("shape", [2, 5, 13])
def test_mass_properties_match_monte_carlo(shape):
    s = clumps.template(CFG, shape)
    mp = clumps.mass_properties(s, RHO)
    vol, inertia = monte_carlo(s)
    assert mp["volume_m3"] == pytest.approx(vol, rel=0.01)
    assert mp["principal_inertia_kg_m2"] == pytest.approx(inertia, rel=0.02)
    assert mp["volume_m3"] < clumps.naive_volume(s)


@pytest.mark.parametrize("shape", [2, 5, 13])
def test_templates_match_table1(shape):
    k = CFG["kernel"]
    dims = clumps.bounding_dims_mm(clumps.template(CFG, shape))
    assert dims["height_mm"] == pytest.approx(k["height_mm"][0], rel=0.01)
    if shape in (5, 13):
        assert dims["width_mm"] == pytest.approx(k["large_width_mm"][0], rel=0.01)
        assert k["large_depth_mm"][0] * 0.95 < dims["depth_mm"] < k["large_depth_mm"][0] * 1.2


def test_paper_radii():
    radii = {s: sorted({round(r * 1e3, 2) for r in clumps.template(CFG, s)[:, 3]}) for s in (1, 2, 5, 13)}
    assert radii == {1: [4.0], 2: [2.54, 4.0], 5: [2.54, 2.7, 2.84], 13: [2.0, 2.5]}


def test_one_sphere_has_geometric_mean_diameter():
    k = CFG["kernel"]
    dg = (k["height_mm"][0] * k["large_width_mm"][0] * k["small_width_mm"][0]) ** (1 / 3)
    assert clumps.bounding_dims_mm(clumps.template(CFG, 1))["height_mm"] == pytest.approx(dg, rel=0.01)


def test_spatial_order_keeps_neighbours_together():
    from physics.fill import spatial_order
    rng = np.random.default_rng(3)
    grid = np.array([(x, y, z) for x in range(4) for y in range(4) for z in range(4)], float)
    pts = grid[rng.permutation(64)] + 0.25                  # one point per cell of side 1
    order = spatial_order(pts, 1.0)
    assert sorted(order) == list(range(64))
    pts = pts[order]
    for block in range(8):                  # Z-order: each run of 8 fills one 2x2x2 block of cells
        cells = np.floor(pts[8 * block:8 * block + 8] / 2.0)
        assert (cells == cells[0]).all()
