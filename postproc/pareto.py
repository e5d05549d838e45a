"""Pareto front of two objectives to minimise, e.g. the predicted bucket and anchor AOR MSE (deg^2)."""
import numpy as np


def non_dominated(f1, f2):
    """Boolean mask of the points (f1[i], f2[i]) that no other point dominates.

    A point dominates another when it is no worse in both objectives and better in one; identical
    points do not dominate each other, so duplicates on the front are all kept. O(n log n)."""
    f1, f2 = np.asarray(f1, dtype=float), np.asarray(f2, dtype=float)
    if f1.shape != f2.shape or f1.ndim != 1:
        raise ValueError(f"objectives must be 1-D arrays of one length, got shapes {f1.shape} and {f2.shape}")
    if not (np.isfinite(f1).all() and np.isfinite(f2).all()):
        raise ValueError("objectives must be finite")
    if f1.size == 0:
        return np.zeros(0, dtype=bool)
    order = np.lexsort((f2, f1))  # by f1, ties by f2
    a, b = f1[order], f2[order]
    prev_min = np.minimum.accumulate(np.concatenate([[np.inf], b[:-1]]))  # best f2 among earlier points
    first = np.maximum.accumulate(np.where(b < prev_min, np.arange(b.size), 0))  # earliest point at that best
    holder = np.concatenate([[0], first[:-1]])
    dominated = (b > prev_min) | ((b == prev_min) & (a[holder] < a))
    mask = np.empty(b.size, dtype=bool)
    mask[order] = ~dominated
    return mask


def front(points, obj1, obj2):
    """The non-dominated rows of DataFrame points on columns obj1 and obj2, sorted by obj1."""
    return points[non_dominated(points[obj1], points[obj2])].sort_values([obj1, obj2])
