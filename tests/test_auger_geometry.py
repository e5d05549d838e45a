"""Auger rig meshes (§Grain auger test): the screw's helix against its
definition, the tube's openings and closures and the hopper's seams by ray
casting, swept volume, export round trip and dimension errors."""
import math

import numpy as np
import pytest

from geometry import auger
from geometry.meshes import merge
from core import config

PAPER = {"tube_inner_diameter_mm": 100.0, "flight_diameter_mm": 90.0, "shaft_diameter_mm": 50.0,
         "pitch_mm": 100.0, "length_mm": 327.0, "intake_length_mm": 206.0, "plate_drop_mm": 150.0}
R, R_FLIGHT, R_SHAFT, PITCH, LENGTH, INTAKE = 0.05, 0.045, 0.025, 0.1, 0.327, 0.206
HALF, HOPPER_TOP = math.radians(60), 0.15
PARTS, INFO = auger.build(PAPER, opening_half_angle_deg=60, hopper_height=HOPPER_TOP)
RNG = np.random.default_rng(11)


def radius(points):
    """Distance [m] of each point from the x axis."""
    return np.hypot(points[:, 1], points[:, 2])


def ray_distance(origins, dirs, mesh, eps=1e-9):
    """Ray parameter t of the nearest hit of origin + t dir on `mesh`, inf where none (Moller-Trumbore)."""
    pts, tris = mesh
    origins, dirs = np.broadcast_arrays(np.atleast_2d(origins).astype(float), np.atleast_2d(dirs).astype(float))
    v0, e1, e2 = pts[tris[:, 0]], pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]]
    p = np.cross(dirs[:, None, :], e2)                        # (rays, triangles, 3)
    det = np.einsum("rti,ti->rt", p, e1)
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=np.abs(det) > 1e-15)
    s = origins[:, None, :] - v0
    q = np.cross(s, e1)
    u = np.einsum("rti,rti->rt", s, p) * inv
    v = np.einsum("ri,rti->rt", dirs, q) * inv
    t = np.einsum("ti,rti->rt", e2, q) * inv
    hit = (inv != 0) & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t > eps)
    return np.where(hit, t, np.inf).min(axis=1)


def yz_directions(angles_from_up, dx=0.0):
    """Ray directions at `angles_from_up` [rad] from +z towards +y (unit in y-z), plus dx along x."""
    a = np.asarray(angles_from_up, float)
    return np.column_stack([np.full_like(a, dx), np.sin(a), np.cos(a)])


def on_axis(xs, n):
    """Each x [m] of `xs` on the axis, repeated n times (to pair with n directions)."""
    return np.column_stack([np.repeat(xs, n), np.zeros(len(xs) * n), np.zeros(len(xs) * n)])


def in_disc(n, r_max, x):
    """n random points in the disc of radius r_max [m] at x [m]."""
    r, a = r_max * np.sqrt(RNG.random(n)), 2 * np.pi * RNG.random(n)
    return np.column_stack([np.full(n, x), r * np.cos(a), r * np.sin(a)])


def rotate(points, axis, angle):
    """Points rotated by `angle` [rad] about `axis` through the origin (right-hand rule, Rodrigues)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    return (points * math.cos(angle) + np.cross(k, points) * math.sin(angle)
            + np.outer(points @ k, k) * (1 - math.cos(angle)))


def helix_phase(points):
    """x - pitch * angle / 2 pi, wrapped into [-pitch/2, pitch/2): 0 on the paper flight's helicoid."""
    ph = points[:, 0] - PITCH * np.arctan2(points[:, 2], points[:, 1]) / (2 * np.pi)
    return (ph + PITCH / 2) % PITCH - PITCH / 2


def test_flight_spans_shaft_to_flight_radius():
    pts, tris = auger.flight(R_SHAFT, R_FLIGHT, PITCH, 0.0, LENGTH)
    r = radius(pts)[tris]
    assert r.min() == pytest.approx(R_SHAFT) and r.max() == pytest.approx(R_FLIGHT)
    assert np.allclose(r.min(axis=1), R_SHAFT) and np.allclose(r.max(axis=1), R_FLIGHT)   # every facet full width
    assert pts[:, 0].min() == pytest.approx(0) and pts[:, 0].max() == pytest.approx(LENGTH)


def test_flight_advances_one_pitch_per_turn_right_handed():
    pts, tris = auger.flight(R_SHAFT, R_FLIGHT, PITCH, 0.0, LENGTH, segments_per_turn=24)
    a, b = pts[tris], pts[np.roll(tris, 1, axis=1)]             # every triangle edge
    dtheta = np.angle(np.exp(1j * (np.arctan2(b[..., 2], b[..., 1]) - np.arctan2(a[..., 2], a[..., 1]))))
    assert np.allclose(b[..., 0] - a[..., 0], PITCH * dtheta / (2 * np.pi), atol=1e-12)
    assert np.abs(dtheta).max() <= 2 * np.pi / 24 + 1e-12
    assert np.abs(helix_phase(pts)).max() < 1e-12


def test_screw_is_flight_and_shaft_over_whole_tube():
    pts, tris = PARTS["screw"]
    assert pts[:, 0].min() == pytest.approx(0) and pts[:, 0].max() == pytest.approx(LENGTH)
    assert radius(pts).max() == pytest.approx(R_FLIGHT)
    a, b, c = (pts[tris[:, i]] for i in range(3))
    along_x = np.abs(np.cross(b - a, c - a)[:, 0]) < 1e-15            # shaft facets; flight facets face x
    shaft_pts = pts[tris[along_x]].reshape(-1, 3)
    assert along_x.sum() == 32 and np.allclose(radius(shaft_pts), R_SHAFT)
    assert shaft_pts[:, 0].min() == 0 and shaft_pts[:, 0].max() == pytest.approx(LENGTH)
    assert len(tris) == 32 + math.ceil(LENGTH / PITCH * 24) * 2
    assert INFO["flight_radius_m"] == pytest.approx((R_SHAFT, R_FLIGHT))
    assert INFO["turns"] == pytest.approx(3.27)


def test_spin_axis_conveys_towards_outlet():
    pts, _ = auger.flight(R_SHAFT, R_FLIGHT, PITCH, 0.0, LENGTH)
    turned = rotate(pts, INFO["conveying_spin_axis"], 0.2)
    assert np.allclose(helix_phase(turned), PITCH * 0.2 / (2 * np.pi))   # helicoid moved +x


def test_tube_vertices_on_tube_radius_but_cap_centre():
    pts, _ = PARTS["tube"]
    r = radius(pts)
    off = ~np.isclose(r, R, rtol=0, atol=1e-12)
    assert off.sum() == 1 and np.allclose(pts[off], 0)
    assert pts[:, 0].min() == 0 and pts[:, 0].max() == pytest.approx(LENGTH)


def test_tube_closed_below_and_sideways_everywhere():
    angles = np.concatenate([np.linspace(HALF + 0.03, np.pi, 25), -np.linspace(HALF + 0.03, np.pi, 25)])
    xs = np.linspace(0.02, LENGTH - 0.02, 30)
    for dx in (-0.1, 0.0, 0.1):
        t = ray_distance(on_axis(xs, len(angles)), np.tile(yz_directions(angles, dx), (len(xs), 1)), PARTS["tube"])
        assert np.all((t > 0.99 * R) & (t <= R + 1e-12))             # hit the wall, not the far side


def test_tube_open_at_top_only_over_intake():
    angles = np.linspace(-(HALF - 0.03), HALF - 0.03, 21)
    dirs = yz_directions(angles)
    inside = np.linspace(0.005, INTAKE - 0.005, 20)
    beyond = np.linspace(INTAKE + 0.005, LENGTH - 0.005, 20)
    assert np.all(np.isinf(ray_distance(on_axis(inside, 21), np.tile(dirs, (20, 1)), PARTS["tube"])))
    t = ray_distance(on_axis(beyond, 21), np.tile(dirs, (20, 1)), PARTS["tube"])
    assert np.all((t > 0.99 * R) & (t <= R + 1e-12))


def test_end_cap_closes_intake_end_and_outlet_is_open():
    start = in_disc(500, 0.95 * R, 0.05)
    assert np.allclose(ray_distance(start, [[-1, 0, 0]], PARTS["tube"]), 0.05)          # hit at x = 0
    near_outlet = in_disc(500, 0.5 * R, LENGTH - 0.02)
    dirs = np.column_stack([np.ones(500), RNG.uniform(-0.5, 0.5, (500, 2))])
    assert np.all(np.isinf(ray_distance(near_outlet, dirs, PARTS["tube"])))


def test_hopper_walls_stand_on_opening_edges():
    pts, _ = PARTS["hopper"]
    bottom = pts[pts[:, 2] < HOPPER_TOP - 1e-12]
    assert np.allclose(radius(bottom), R) and bottom[:, 2].min() == pytest.approx(R * math.cos(HALF))
    assert np.abs(pts[:, 1]).max() == pytest.approx(R * math.sin(HALF))
    assert pts[:, 0].min() == 0 and pts[:, 0].max() == pytest.approx(INTAKE)
    tube_pts = PARTS["tube"][0]
    assert all(np.isclose(tube_pts, b, rtol=0, atol=1e-12).all(axis=1).any() for b in bottom)   # shared vertices


def test_hopper_leaves_tube_bore_clear():
    start = in_disc(1000, 0.97 * R, -0.01)
    assert np.all(np.isinf(ray_distance(start, [[1, 0, 0]], PARTS["hopper"])))   # no lip across the bore


def test_grain_in_hopper_leaves_only_through_tube_outlet():
    n, w = 3000, R * math.sin(HALF)
    box = merge(PARTS["tube"], PARTS["hopper"])
    start = np.column_stack([RNG.uniform(0.005, INTAKE - 0.005, n), RNG.uniform(-w + 0.005, w - 0.005, n),
                             RNG.uniform(R, HOPPER_TOP - 0.005, n)])
    dirs = RNG.normal(size=(n, 3))
    dirs[:, 2] = -np.abs(dirs[:, 2])                           # downward half-space: the top is open
    t = ray_distance(start, dirs, box)
    esc = np.isinf(t)
    assert esc.any() and np.all(dirs[esc, 0] > 0)
    at_outlet = start[esc] + dirs[esc] * ((LENGTH - start[esc, 0]) / dirs[esc, 0])[:, None]
    assert np.all(radius(at_outlet) < R)


def test_no_gap_at_hopper_tube_seams():
    delta, w, zc = 5e-4, R * math.sin(HALF), R * math.cos(HALF)
    xs = np.linspace(0.01, INTAKE - 0.01, 9)
    arc = np.linspace(np.pi / 2 - HALF, np.pi / 2 + HALF, 13)[1:-1]
    beyond = np.vstack([np.column_stack([xs, np.full(9, s * (w + delta)), np.full(9, zc)]) for s in (1, -1)]
                       + [np.column_stack([np.full(11, x), R * np.cos(arc), R * np.sin(arc) + dz])
                          for x, dz in ((-delta, 0.0), (INTAKE + delta, delta))])
    centre = np.array([INTAKE / 2, 0.0, (R + HOPPER_TOP) / 2])
    t = ray_distance(np.tile(centre, (len(beyond), 1)), beyond - centre, merge(PARTS["tube"], PARTS["hopper"]))
    assert np.all(t < 1)                                       # stopped before the point just past the seam


def test_plate_is_one_triangle_under_outlet():
    pts, tris = PARTS["plate"]
    assert len(tris) == 1 and np.allclose(pts[:, 2], -R - 0.15) and INFO["plate_z_m"] == pytest.approx(-R - 0.15)
    t = ray_distance([[LENGTH + 0.05, 0.0, -R], [LENGTH - 0.4, 0.3, -R]], [[0, 0, -1]], PARTS["plate"])
    assert t == pytest.approx([0.15, 0.15])


def test_swept_volume_per_turn_matches_formula_and_mesh():
    assert INFO["swept_volume_per_turn_m3"] == pytest.approx(math.pi / 4 * (0.09 ** 2 - 0.05 ** 2) * 0.1, rel=1e-12)
    pts, tris = PARTS["screw"]
    a, b, c = (pts[tris[:, i]] for i in range(3))
    projected = 0.5 * np.abs(np.cross(b - a, c - a)[:, 0]).sum()   # shaft facets project to nothing
    assert projected * PITCH / INFO["turns"] == pytest.approx(INFO["swept_volume_per_turn_m3"], rel=0.015)


def test_facet_counts_modest_and_no_degenerate_facets():
    assert INFO["facets"] == {name: len(tris) for name, (_, tris) in PARTS.items()}
    assert sum(INFO["facets"].values()) < 500
    for pts, tris in PARTS.values():
        a, b, c = (pts[tris[:, i]] for i in range(3))
        assert np.linalg.norm(np.cross(b - a, c - a), axis=1).min() > 1e-6


def test_stl_round_trip(tmp_path):
    paths = auger.export(PARTS, tmp_path)
    assert len(paths) == 2 * len(PARTS) and all(p.is_file() and p.parent == tmp_path for p in paths)
    for name, (pts, tris) in PARTS.items():
        back_pts, back_tris = auger.from_stl(tmp_path / f"auger_{name}.stl")
        assert len(back_tris) == len(tris)
        assert np.allclose([back_pts.min(0), back_pts.max(0)], [pts.min(0), pts.max(0)], atol=1e-6)
    mm_pts, _ = auger.from_stl(tmp_path / "auger_tube.stl", scale=1e3)
    assert mm_pts[:, 0].max() == pytest.approx(LENGTH * 1e3, rel=1e-6)


def test_stl_without_triangles_is_refused(tmp_path):
    path = tmp_path / "empty.stl"
    path.write_text("solid empty\nendsolid empty\n")
    with pytest.raises(ValueError, match="no triangles"):
        auger.from_stl(path)


@pytest.mark.parametrize("key, value", [("shaft_diameter_mm", 90.0), ("flight_diameter_mm", 100.0),
                                        ("flight_diameter_mm", 40.0), ("intake_length_mm", 327.0),
                                        ("pitch_mm", 0.0), ("length_mm", -327.0),
                                        ("tube_inner_diameter_mm", math.nan)])
def test_inconsistent_dimensions_name_the_key(key, value):
    with pytest.raises(ValueError, match=key):
        auger.build(dict(PAPER, **{key: value}))


@pytest.mark.parametrize("option, value", [("opening_half_angle_deg", 0.0), ("opening_half_angle_deg", 90.0),
                                           ("hopper_height", 0.04), ("plate_drop", 0.0)])
def test_bad_options_name_the_option(option, value):
    with pytest.raises(ValueError, match=option):
        auger.build(PAPER, **{option: value})


def test_config_table_is_the_paper_auger():
    _, info = auger.build(config.load()["rigs"]["auger"])
    assert info == INFO
