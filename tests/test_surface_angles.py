"""Surface profiles, angle fits and MSE on synthetic sphere piles of known angle."""
import math
import time

import numpy as np
import pytest

from measure import angles, mse, surface
from core import config, lab

R = 4e-3                                          # sphere radius [m]
BUCKET_L = 0.25                                   # lab bucket length [m]
CELL = 5e-3                                       # lab grid [m]
HALF_SIDE = 50.5e-3                               # lab anchor plate half side [m]
TOL_DEG = 1.5


def layer(x, y, z_of, keep=None, seed=0, jitter=5e-4):
    """Spheres of radius R on the grid x * y with centres at z_of(x, y) +- jitter [m]."""
    X, Y = (a.ravel() for a in np.meshgrid(x, y, indexing="ij"))
    Z = z_of(X, Y) + np.random.default_rng(seed).uniform(-jitter, jitter, X.size)
    sel = np.ones(X.size, bool) if keep is None else keep(X, Y)
    return np.column_stack([X, Y, Z])[sel], np.full(sel.sum(), R)


def bucket_profile(angle_deg, cap=np.inf):
    """Cell centres and top_surface of a drained slope ending at the gate, capped at height cap."""
    t = math.tan(math.radians(angle_deg))
    c, r = layer(np.arange(0, BUCKET_L, 4e-3), np.arange(-0.06, 0.06, 4e-3),
                 lambda x, y: np.minimum((BUCKET_L - x) * t, cap) + R)
    edges = np.arange(0, BUCKET_L + 1e-9, CELL)
    return 0.5 * (edges[1:] + edges[:-1]), surface.top_surface(c, r, edges, (-0.01, 0.01))


def heap(face_deg, keep, center=(0.01, -0.02), floor=0.03):
    """Square-pyramid heap on the anchor plate: faces +x, +y, -x, -y at face_deg; 12.5 mm at the edge."""
    t = np.tan(np.radians(face_deg))
    top = 12.5e-3 + HALF_SIDE * t.max()
    g = np.arange(-HALF_SIDE + R, HALF_SIDE - R + 1e-9, 3e-3)
    c, r = layer(g, g, lambda x, y: floor + top - np.maximum.reduce([x * t[0], y * t[1], -x * t[2], -y * t[3]]),
                 keep=keep)
    c[:, :2] += center
    return angles.heap_angles(c, r, center, HALF_SIDE, floor=floor)


def outside_tube(x, y):
    return np.hypot(x, y) >= angles.LAB_TUBE_RADIUS_M + R


# ---------------------------------------------------------------- surface


def test_top_surface_single_sphere_is_exact():
    c, r = np.array([[0.010, 0.0, 0.020]]), np.array([R])
    edges = np.array([0.000, 0.005, 0.008, 0.012, 0.017, 0.030])
    h = surface.top_surface(c, r, edges, (-0.001, 0.001), floor=0.005)
    # cells: 5 mm short of the sphere, touching its side, containing the centre, 2 mm off, out of reach
    expected = [0.0, 0.015 + math.sqrt(R ** 2 - 0.002 ** 2), 0.015 + R,
                0.015 + math.sqrt(R ** 2 - 0.002 ** 2), 0.0]
    assert h == pytest.approx(expected, abs=1e-12)
    band_off = surface.top_surface(c, r, edges[2:4], (0.003, 0.010))          # band 3 mm to the side
    assert band_off == pytest.approx([0.020 + math.sqrt(R ** 2 - 0.003 ** 2)], abs=1e-12)


def test_empty_cells_have_zero_height():
    c, r = layer(np.arange(0.0, 0.1, 4e-3), np.arange(-0.02, 0.02, 4e-3), lambda x, y: np.full_like(x, R))
    h = surface.top_surface(c, r, np.arange(0.0, 0.2 + 1e-9, CELL), (-0.01, 0.01))
    assert np.all(h[(np.arange(h.size) + 0.5) * CELL > 0.1 + R] == 0.0)
    assert np.all(h[:10] > 1.5 * R)
    assert np.all(surface.top_surface(c, r, [0.0, 0.1], (0.05, 0.06)) == 0.0)


def test_silhouette_and_radial_single_sphere():
    c, r = np.array([[0.03, 0.04, 0.01]]), np.array([R])
    # along the diagonal towards the sphere (s = 50 mm, lateral offset 0), from the origin
    d = (0.6, 0.8)
    h = surface.silhouette(c, r, (0, 0), d, [0.040, 0.045, 0.047, 0.049, 0.060])
    assert h == pytest.approx([0.0, 0.01 + math.sqrt(R ** 2 - 0.003 ** 2), 0.01 + math.sqrt(R ** 2 - 0.001 ** 2),
                               0.01 + R], abs=1e-12)
    # along +x the sphere sits 40 mm to the side: seen from the side, cut off by a narrow strip
    assert surface.silhouette(c, r, (0, 0), (1, 0), [0.029, 0.031]) == pytest.approx([0.01 + R])
    assert surface.silhouette(c, r, (0, 0), (1, 0), [0.029, 0.031], half_width=0.038) == pytest.approx(
        [0.01 + math.sqrt(R ** 2 - 0.002 ** 2)])
    rings = surface.radial_surface(c, r, (0, 0), [0.0, 0.045, 0.0475, 0.0545, 0.06])
    assert rings == pytest.approx([0.0, 0.01 + math.sqrt(R ** 2 - 0.0025 ** 2), 0.01 + R, 0.0], abs=1e-12)
    towards, away = ((0.6, 0.8), 0.1), ((-0.6, -0.8), 0.1)
    assert surface.radial_surface(c, r, (0, 0), [0.045, 0.055], sector=towards) == pytest.approx([0.01 + R])
    assert surface.radial_surface(c, r, (0, 0), [0.045, 0.055], sector=away) == pytest.approx([0.0])


def test_surface_is_fast_on_many_spheres():
    c = np.random.default_rng(1).uniform([0, -0.06, 0], [0.25, 0.06, 0.2], (20000, 3))
    start = time.perf_counter()
    surface.top_surface(c, np.full(20000, R), np.arange(0, 0.25 + 1e-9, CELL), (-0.01, 0.01))
    surface.radial_surface(c, np.full(20000, R), (0.12, 0), np.arange(0, 0.15 + 1e-9, CELL))
    assert time.perf_counter() - start < 0.5


# ---------------------------------------------------------------- angles


@pytest.mark.parametrize("angle_deg", [21.1, 35.0])
def test_bucket_angle_of_a_plain_slope(angle_deg):
    x, h = bucket_profile(angle_deg)
    fit = angles.bucket_angle(x, h, BUCKET_L)
    assert fit["angle_deg"] == pytest.approx(angle_deg, abs=TOL_DEG)
    assert fit["plateau_cells"] == 0
    assert fit["r2"] > 0.99 and fit["used"].sum() > 40


def test_drained_bucket_is_flat_with_no_plateau():
    x = np.arange(CELL / 2, BUCKET_L, CELL)
    h = np.zeros_like(x)
    h[10] = 2 * R                                  # one kernel left in the box
    with np.errstate(all="raise"):
        fit = angles.bucket_angle(x, h, BUCKET_L)
    assert fit["method"] == "flat" and fit["angle_deg"] == 0.0 and fit["plateau_cells"] == 0


def test_bucket_angle_excludes_a_plateau_by_the_back_wall():
    x, h = bucket_profile(35.0, cap=0.1)
    fit = angles.bucket_angle(x, h, BUCKET_L)
    knee = BUCKET_L - 0.1 / math.tan(math.radians(35.0))
    assert fit["angle_deg"] == pytest.approx(35.0, abs=TOL_DEG)
    assert abs(fit["plateau_cells"] - np.sum(x < knee)) <= 1
    assert not fit["used"][x < knee].any()


def test_bucket_angle_ignores_cells_past_the_gate():
    x, h = bucket_profile(21.1)
    fit = angles.bucket_angle(np.append(x, BUCKET_L + 0.01), np.append(h, 0.05), BUCKET_L)
    assert fit["angle_deg"] == pytest.approx(21.1, abs=TOL_DEG)
    assert fit["s"].size == x.size


def test_slope_angle_exclusions_and_fallbacks():
    s = np.arange(10) * 0.01
    h = np.array([0.10, 0.10, 0.095, 0.07, 0.05, 0.03, 0.01, 0.005, 0.0, 0.0])
    fit = angles.slope_angle(s, h)
    assert fit["used"].tolist() == [False, False, False, True, True, True, True, False, False, False]
    assert fit["angle_deg"] == pytest.approx(math.degrees(math.atan(2.0)))
    assert fit["slope"] == pytest.approx(-2.0) and fit["r2"] == pytest.approx(1.0)
    assert fit["method"] == "flank"
    short = angles.slope_angle(s[:4], h[:4])          # too short to exclude top and toe: fit every cell
    assert short["method"] == "all_cells" and short["used"].all()
    assert short["slope"] == pytest.approx(np.polyfit(s[:4], h[:4], 1)[0])
    drained = angles.slope_angle(s, np.zeros_like(s))  # all grain ran off: a result, angle 0
    assert drained["method"] == "flat" and drained["angle_deg"] == 0.0


def test_heap_angles_of_a_pyramid_around_the_tube():
    res = heap(np.full(4, 29.8), outside_tube)
    assert res["angles_deg"] == pytest.approx([29.8] * 4, abs=TOL_DEG)
    assert res["mean_deg"] == pytest.approx(29.8, abs=TOL_DEG)


def test_heap_angles_tell_the_sides_apart():
    faces = [25.0, 30.0, 35.0, 28.0]
    assert heap(np.array(faces), outside_tube)["angles_deg"] == pytest.approx(faces, abs=TOL_DEG)


def test_heap_that_does_not_reach_the_tube():
    # crater: no grain within 15 mm of the axis; +x side: no grain between the tube and x = 20 mm
    crater = heap(np.full(4, 29.8), lambda x, y: np.hypot(x, y) >= 0.015)
    assert crater["angles_deg"] == pytest.approx([29.8] * 4, abs=TOL_DEG)
    gap = heap(np.full(4, 29.8), lambda x, y: outside_tube(x, y) & ((x < 0) | (x >= 0.02)))
    assert gap["angles_deg"] == pytest.approx([29.8] * 4, abs=TOL_DEG)
    plus_x = gap["fits"][0]
    assert np.all(plus_x["h"][plus_x["s"] < 0.012] == 0.0) and not plus_x["used"][plus_x["s"] < 0.02].any()


@pytest.mark.parametrize("angle_deg", [16.7, 24.4])
def test_pile_angle_of_a_cone(angle_deg):
    t = math.tan(math.radians(angle_deg))
    base, axis = 0.15, np.array([0.3, -0.2])
    g = np.arange(-base, base + 1e-9, 4e-3)
    # sphere tops touch the cone h = (base - rho) tan
    c, r = layer(g, g, lambda x, y: (base - np.hypot(x, y)) * t - R / math.cos(math.atan(t)),
                 keep=lambda x, y: np.hypot(x, y) <= base)
    c[:, :2] += axis
    res = angles.pile_angle(c, r)
    assert res["angle_deg"] == pytest.approx(angle_deg, abs=TOL_DEG)
    assert res["height_m"] == pytest.approx(base * t, abs=2e-3)
    assert res["base_radius_m"] == pytest.approx(base, abs=CELL)
    assert angles.pile_angle(c, r, axis_xy=axis)["angle_deg"] == pytest.approx(res["angle_deg"], abs=0.2)


def test_a_low_heap_ringed_by_one_flat_layer_reads_its_flank_whatever_the_floor_offset():
    """A 9.5 deg heap 38 mm high with an apron of single kernels lying flat (one kernel diameter high,
    as around the default run's 1.5 kg heap): the flank stops above the apron, so a floor read 0.05 mm
    lower (the kernels' overlap with the plate) does not move the angle."""
    t, base = math.tan(math.radians(9.5)), 0.25
    g = np.arange(-0.3, 0.3 + 1e-9, 8e-3)
    cone = layer(g, g, lambda x, y: np.maximum((base - np.hypot(x, y)) * t - R, R), jitter=1e-5,
                 keep=lambda x, y: np.hypot(x, y) <= 0.3)
    for floor in (0.0, -5e-5):
        assert angles.pile_angle(*cone, floor=floor)["angle_deg"] == pytest.approx(9.5, abs=TOL_DEG)  # toe at 8 mm: 6.2


# ---------------------------------------------------------------- saturation, flank length

QUICK_HALF = 40e-3                                # quick-profile anchor plate half side [m]
QUICK_FILL = 27e-3                                # quick profile: fill depth above the rim top [m]
RIM = 12.5e-3
FLOOR = 0.06                                      # rim top after the lift [m]


def quick_heap(centers, radii, fill_height_m=QUICK_FILL, **kw):
    """heap_angles on the quick-profile plate."""
    return angles.heap_angles(centers, radii, (0.0, 0.0), QUICK_HALF, floor=FLOOR, fill_height_m=fill_height_m,
                              **kw)


def cone(angle_deg, cap=np.inf, toe=0.0):
    """Surface layer of a cone, toe at the plate edge `toe` [m] above the floor (sphere tops on it), cut flat
    at height cap [m]."""
    t = math.tan(math.radians(angle_deg))

    def top(x, y):
        return np.minimum(toe + (QUICK_HALF - np.hypot(x, y)) * t, cap)

    def centre(x, y):
        return FLOOR + top(x, y) - np.where(top(x, y) < cap, R / math.cos(math.atan(t)), R)

    g = np.arange(-QUICK_HALF + R, QUICK_HALF - R + 1e-9, 3e-3)
    return layer(g, g, centre, keep=lambda x, y: outside_tube(x, y) & (np.hypot(x, y) <= QUICK_HALF))


def column():
    """The lifted fill that did not slump: touching spheres over the whole plate, rim bottom to a flat top."""
    g = np.arange(-QUICK_HALF + R, QUICK_HALF - R + 1e-9, 2 * R)
    z = np.arange(FLOOR + QUICK_FILL - R, FLOOR - RIM, -2 * R)
    X, Y, Z = (a.ravel() for a in np.meshgrid(g, g, z, indexing="ij"))
    Z = Z + np.random.default_rng(0).uniform(-5e-4, 5e-4, Z.size)
    keep = outside_tube(X, Y)
    return np.column_stack([X, Y, Z])[keep], np.full(keep.sum(), R)


@pytest.mark.parametrize("angle_deg", [20.0, 30.0, 40.0])
def test_cone_on_the_quick_plate_is_not_saturated(angle_deg):
    res = quick_heap(*cone(angle_deg))
    assert res["mean_deg"] == pytest.approx(angle_deg, abs=TOL_DEG)
    assert not res["saturated"] and res["saturation_reason"] is None
    assert not any(res["flat_top_sides"]) and max(res["edge_height_frac"]) < 0.3
    assert res["apex_height_m"] < 0.9 * QUICK_FILL
    assert min(res["flank_cells"]) >= 4 and min(res["flank_len_kernels"]) >= 1.0


def test_lab_pyramids_are_not_saturated():
    for faces in ([29.8] * 4, [25.0, 30.0, 35.0, 28.0]):
        res = heap(np.array(faces), outside_tube)
        assert not res["saturated"] and res["saturation_reason"] is None


def test_flat_topped_column_is_saturated():
    c, r = column()
    res = quick_heap(c, r)
    assert max(res["angles_deg"]) < 5.0                          # the angle reads the flat top
    assert res["saturated"] and res["flat_top_sides"] == [True] * 4
    assert res["apex_height_m"] == pytest.approx(QUICK_FILL, abs=1e-3)
    assert min(res["edge_height_frac"]) > 0.9 and res["top_flat_frac"] > 0.9
    assert "flat top reaches the plate edge on 4 of 4 sides" in res["saturation_reason"]
    assert "of the fill height" in res["saturation_reason"]
    without_fill = quick_heap(c, r, fill_height_m=None)
    assert without_fill["saturated"] and "fill height" not in without_fill["saturation_reason"]


def test_saturation_criteria_are_keywords():
    c, r = column()
    fill_only = quick_heap(c, r, min_sides=5)                    # side criterion off: the fill criterion alone
    assert fill_only["saturated"] and fill_only["saturation_reason"].startswith(
        f"apex at {fill_only['apex_height_m'] / QUICK_FILL:.0%} of the fill height")
    assert not quick_heap(c, r, min_sides=5, fill_height_m=2 * QUICK_FILL)["saturated"]
    assert not quick_heap(c, r, min_sides=5, flat_frac=1.01)["saturated"]


def test_flat_top_near_the_plate_edge_is_saturated():
    # steep flank on the outer quarter only: the edge is low, but too few sloping cells remain on each side
    res = quick_heap(*cone(60.0, cap=QUICK_FILL), fill_height_m=None)
    assert max(res["edge_height_frac"]) < 0.6 and max(res["flank_cells"]) < 4
    assert res["saturated"] and "4 of 4 sides" in res["saturation_reason"]
    # cut at the fill depth but with a long flank: the angle is read on the flank, not saturated
    long_flank = quick_heap(*cone(50.0, cap=QUICK_FILL))
    assert long_flank["mean_deg"] == pytest.approx(50.0, abs=2.0) and not long_flank["saturated"]


def test_a_low_heap_with_few_sloping_cells_is_not_material_limited():
    """The same short flanks on a heap far below the fill it had: a small plate, not the material, limits it."""
    c, r = cone(60.0, cap=QUICK_FILL)
    res = quick_heap(c, r, fill_height_m=3 * QUICK_FILL)
    assert max(res["flank_cells"]) < 4 and max(res["edge_height_frac"]) < 0.6
    assert not res["saturated"] and res["saturation_reason"] is None


def test_a_low_heap_whose_toe_stands_high_is_not_material_limited():
    """Measured on the quick rig (Table 2, seed 12): a 22 deg heap whose toe stands at 65 % of an apex a third
    of the fill it had. The toe is high because the rim holds grain back, not because the material ran out."""
    c, r = cone(20.0, toe=0.025)
    res = quick_heap(c, r, fill_height_m=3 * QUICK_FILL)
    assert min(res["edge_height_frac"]) > 0.6 and res["apex_height_m"] < 0.5 * 3 * QUICK_FILL
    assert res["mean_deg"] == pytest.approx(20.0, abs=TOL_DEG)
    assert not res["saturated"] and res["saturation_reason"] is None
    used_up = quick_heap(c, r, fill_height_m=res["apex_height_m"])        # the same heap with no material left
    assert used_up["saturated"] and "flat top reaches the plate edge on 4 of 4 sides" in used_up["saturation_reason"]


@pytest.mark.parametrize("cap, method", [(0.015, "all_cells"), (0.02, "flank")])
def test_bucket_short_flank_is_flagged(cap, method):
    x, h = bucket_profile(35.0, cap=cap)                         # the fill top meets the slope near the gate
    fit = angles.bucket_angle(x, h, BUCKET_L)
    assert fit["method"] == method and fit["flank_cells"] < 4 and fit["flank_too_short"]
    assert fit["flank_len_kernels"] == pytest.approx(fit["flank_cells"] * CELL / angles.KERNEL_DIAMETER_M)
    assert fit["reason"].startswith(f"sloping cells: {fit['flank_cells']} ")


def test_bucket_that_did_not_flow_is_flagged():
    x = np.arange(CELL / 2, BUCKET_L, CELL)
    h = np.full_like(x, 0.1)
    h[-1] += 1e-4                                                # crest at the gate cell: a flank of one cell
    fit = angles.bucket_angle(x, h, BUCKET_L)
    assert fit["method"] == "flat" and fit["angle_deg"] == 0.0
    assert fit["flank_cells"] == 0 and fit["flank_too_short"]


def test_bucket_long_flank_is_not_flagged():
    fit = angles.bucket_angle(*bucket_profile(21.1), BUCKET_L)
    assert not fit["flank_too_short"] and fit["reason"] is None
    assert fit["flank_cells"] == fit["used"].sum() and fit["flank_len_kernels"] > 20
    x, h = bucket_profile(35.0, cap=0.03)                        # 6 sloping cells = 3.75 kernel diameters
    default = angles.bucket_angle(x, h, BUCKET_L)
    stricter = angles.bucket_angle(x, h, BUCKET_L, min_flank_kernels=4.0)
    assert not default["flank_too_short"] and stricter["flank_too_short"]
    assert stricter["angle_deg"] == default["angle_deg"]
    drained = np.zeros(50)
    drained[10] = 2 * R                                          # angle 0 is the result, not a short flank
    assert not angles.bucket_angle(np.arange(CELL / 2, BUCKET_L, CELL), drained, BUCKET_L)["flank_too_short"]


# ---------------------------------------------------------------- MSE


def test_bucket_mse_is_eq1():
    assert mse.bucket_mse([10.0, 20.0, 30.0], [12.0, 17.0, 30.0]) == pytest.approx((4 + 9 + 0) / 3)
    with pytest.raises(ValueError):
        mse.bucket_mse([1.0, 2.0], [1.0, 2.0, 3.0])


def test_anchor_mse_is_eq2():
    assert mse.anchor_mse([28.0, 31.0, 29.8, 33.8], 29.8) == pytest.approx((1.8 ** 2 + 1.2 ** 2 + 0 + 16) / 4)
    assert mse.anchor_mse([28.0, 31.0], [27.0, 33.0]) == pytest.approx((1 + 4) / 2)


def test_lab_profile_and_rig_profile():
    cfg = config.load()
    x, h = lab.lab_profile(config.data_path(cfg, cfg["lab"]["bucket_profile_csv"]))
    assert x.size == 50 and x[0] == 2.5 and x[-1] == 247.5
    xr, hr = lab.profile_for_rig(x, h, 250.0, 125.0, 5.0)
    assert xr == pytest.approx(np.arange(2.5, 125, 5.0))
    assert hr == pytest.approx(h[-25:], abs=1e-9)                  # the lab cells nearest the gate
    # the shipped CSV holds (250 - x) tan(21.1 deg) rounded to 0.001 mm
    assert hr == pytest.approx((125.0 - xr) * math.tan(math.radians(21.1)), abs=5e-4)
    x4, h4 = lab.profile_for_rig(x, h, 250.0, 60.0, 4.0)           # other cells: interpolated on d
    inner = 60.0 - x4 > 2.5                                        # the gate cell: nearest lab cell
    assert h4[inner] == pytest.approx((60.0 - x4[inner]) * math.tan(math.radians(21.1)), abs=5e-4)
    assert h4[~inner] == pytest.approx([h[-1]])
    for too_long, not_whole in ((300.0, 5.0), (62.0, 4.0)):
        with pytest.raises(ValueError):
            lab.profile_for_rig(x, h, 250.0, too_long, not_whole)


def test_lab_profile_rejects_a_wrong_header(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("# comment\nx,h\n1,2\n")
    with pytest.raises(ValueError):
        lab.lab_profile(path)


def test_level_cells_give_a_flat_angle_not_nan():
    """Grain left as an even layer (all cells at one height): angle 0, a finite r2 (a drained rig is a result)."""
    fit = angles.slope_angle(np.arange(6) * 5e-3, np.full(6, 0.012))
    assert abs(fit["angle_deg"]) < 1e-9 and fit["r2"] == 0.0
