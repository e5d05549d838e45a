"""The anchor heap's shared-apex cone estimators (measure.heap_fit) on synthetic cones of spheres of known angle:
they read the angle, rise with it, find an offset apex, and pool the sides (a disturbed side moves them less
than it moves its own fit)."""
import numpy as np
import pytest

from measure import angles, heap_fit

R = 4e-3                   # sphere radius [m]
HALF = 40e-3               # plate half side [m]
FLOOR = 0.06               # rim top [m]
TOE = 4e-3                 # the steepest face's height at the plate edge [m]
TOL_DEG = 1.0


def cone(angle_deg, apex_xy=(0.0, 0.0), steeper_px=0.0, noise_px=0.0, seed=0):
    """Spheres (centres, radii) whose tops lie on a cone of angle_deg about apex_xy [m] (+- 0.2 mm jitter), the
    quadrant around +x at angle_deg + steeper_px and its centres +- noise_px [m] (normal sd); the steepest face is
    TOE above the floor at the plate edge, no sphere inside the tube."""
    g = np.arange(-HALF + R, HALF - R + 1e-9, 3e-3)
    X, Y = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    keep = np.hypot(X, Y) >= angles.LAB_TUBE_RADIUS_M + R
    X, Y = X[keep], Y[keep]
    px = X - apex_xy[0] > np.abs(Y - apex_xy[1])
    t = np.tan(np.radians(np.where(px, angle_deg + steeper_px, angle_deg)))
    rng = np.random.default_rng(seed)
    top = TOE + HALF * np.tan(np.radians(angle_deg + max(steeper_px, 0.0))) - t * np.hypot(X - apex_xy[0], Y - apex_xy[1])
    Z = FLOOR + top - R / np.cos(np.arctan(t)) + rng.uniform(-2e-4, 2e-4, X.size) + px * rng.normal(0, noise_px, X.size)
    return np.column_stack([X, Y, Z]), np.full(X.size, R)


ESTIMATORS = {"silhouettes": heap_fit.cone_silhouettes, "surface": heap_fit.cone_surface}


def fit(name, spheres):
    return ESTIMATORS[name](*spheres, HALF, floor=FLOOR)


@pytest.mark.parametrize("name", ESTIMATORS)
@pytest.mark.parametrize("angle_deg", [25.0, 35.0])
def test_a_cone_reads_its_angle(name, angle_deg):
    res = fit(name, cone(angle_deg))
    assert res["angle_deg"] == pytest.approx(angle_deg, abs=TOL_DEG)
    assert res["parts_deg"] == pytest.approx([angle_deg] * 4, abs=2 * TOL_DEG)
    assert res["cells"] > (30 if name == "silhouettes" else 300)
    assert np.hypot(*res["apex_offset_m"]) < 1e-3


def test_todays_estimator_reads_the_same_cones():
    for angle_deg in (25.0, 35.0):
        res = angles.heap_angles(*cone(angle_deg), (0.0, 0.0), HALF, floor=FLOOR)
        assert res["mean_deg"] == pytest.approx(angle_deg, abs=TOL_DEG)


@pytest.mark.parametrize("name", ESTIMATORS)
def test_a_steeper_cone_reads_steeper(name):
    low, high = (fit(name, cone(a))["angle_deg"] for a in (25.0, 35.0))
    assert high - low == pytest.approx(10.0, abs=1.5)


@pytest.mark.parametrize("name", ESTIMATORS)
def test_an_offset_apex_is_found(name):
    res = fit(name, cone(30.0, apex_xy=(3e-3, -2e-3)))
    assert res["angle_deg"] == pytest.approx(30.0, abs=TOL_DEG)
    assert res["apex_offset_m"] == pytest.approx((3e-3, -2e-3), abs=1e-3)


def test_the_margins_leave_out_cells_near_the_crest_and_the_tube():
    spheres = cone(30.0)
    whole = heap_fit.cone_silhouettes(*spheres, HALF, floor=FLOOR)
    today = heap_fit.cone_silhouettes(*spheres, HALF, floor=FLOOR, top_margin=None)
    assert today["cells"] < whole["cells"] - 8 and today["angle_deg"] == pytest.approx(30.0, abs=2 * TOL_DEG)
    for name, est in ESTIMATORS.items():
        # the first kernel against the tube tops a flat cap: fitted, it flattens the cone
        cap = est(*spheres, HALF, floor=FLOOR, inner=0.0)
        assert cap["cells"] > fit(name, spheres)["cells"] and cap["angle_deg"] < 29.0


@pytest.mark.parametrize("name", ESTIMATORS)
def test_a_steeper_side_moves_the_shared_fit_less_than_its_own(name):
    base, tilted = fit(name, cone(30.0)), fit(name, cone(30.0, steeper_px=6.0))
    own = tilted["parts_deg"][0] - base["parts_deg"][0]
    shared = tilted["angle_deg"] - base["angle_deg"]
    assert own > 2.0 and abs(shared) < 0.5 * own       # (the surface's apex offset takes up part of the asymmetry)
    assert name == "surface" or 0.0 < shared < 0.4 * own    # the 4 sides' pooled slope: about a quarter of it
    assert tilted["parts_deg"][1:] == pytest.approx(base["parts_deg"][1:], abs=0.5)


@pytest.mark.parametrize("name", ESTIMATORS)
def test_noise_on_one_side_moves_the_shared_fit_less_than_its_own(name):
    base = fit(name, cone(30.0))
    moves = np.array([[abs(r["parts_deg"][0] - base["parts_deg"][0]), abs(r["angle_deg"] - base["angle_deg"])]
                      for r in (fit(name, cone(30.0, noise_px=2e-3, seed=s)) for s in range(5))])
    own, shared = moves.mean(axis=0)
    assert own > 0.3 and shared < 0.6 * own
