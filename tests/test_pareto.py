"""Non-dominated front of two objectives to minimise."""
import numpy as np
import pandas as pd
import pytest

from postproc.pareto import front, non_dominated


def test_hand_made_front():
    #            0    1    2    3    4    5    6    7
    bucket = [1.0, 2.0, 3.0, 2.0, 4.0, 1.0, 5.0, 2.0]
    anchor = [5.0, 3.0, 1.0, 4.0, 1.0, 6.0, 0.5, 3.0]
    # 3 is dominated by 1, 4 by 2, 5 by 0; 1 and 7 are identical and both kept
    assert list(non_dominated(bucket, anchor)) == [True, True, True, False, False, False, True, True]


def test_front_table_sorted():
    points = pd.DataFrame({"mse_bucket": [4.0, 1.0, 2.0, 3.0], "mse_anchor": [1.0, 9.0, 2.0, 3.0], "cc": range(4)})
    out = front(points, "mse_bucket", "mse_anchor")
    assert list(out["cc"]) == [1, 2, 0]


def test_matches_brute_force():
    rng = np.random.default_rng(0)
    f = rng.integers(0, 8, size=(300, 2)).astype(float)  # integers: many ties and duplicates
    better_eq = (f[:, None, :] <= f[None, :, :]).all(axis=2)
    strictly = (f[:, None, :] < f[None, :, :]).any(axis=2)
    brute = ~(better_eq & strictly).any(axis=0)  # column j: does any i dominate j
    assert np.array_equal(non_dominated(f[:, 0], f[:, 1]), brute)


def test_bad_input():
    assert non_dominated([], []).size == 0
    with pytest.raises(ValueError, match="finite"):
        non_dominated([1.0, np.nan], [1.0, 2.0])
    with pytest.raises(ValueError, match="shapes"):
        non_dominated([1.0], [1.0, 2.0])
