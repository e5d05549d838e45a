"""Steady-state mass flow from a discharged-mass series (§Grain auger test:
the lab sampled the scale at 4 Hz and fitted the steady part linearly)."""
import numpy as np


def resample(t, m, hz):
    """The series (t [s], m [kg]) read at `hz` like the lab scale (last value at or before each tick)."""
    t, m = np.asarray(t, float), np.asarray(m, float)
    ticks = np.arange(t[0], t[-1] + 1e-12, 1.0 / hz)
    idx = np.searchsorted(t, ticks + 1e-12, side="right") - 1
    return ticks, m[idx]


def steady_rate(t, m, start_fraction=0.4):
    """Slope [kg/s] of a least-squares line over the steady part of m(t), its R2 and window.

    The steady part is taken as the last (1 - start_fraction) of the time after the first
    discharge (the screw fills first); at least 3 samples are used, else the fit is marked
    'short'. No discharge at all gives rate 0 (method 'none').
    """
    t, m = np.asarray(t, float), np.asarray(m, float)
    flowing = np.flatnonzero(m > 0)
    if flowing.size == 0:
        return {"rate_kg_s": 0.0, "r2": 0.0, "window_s": [float(t[0]), float(t[-1])], "method": "none"}
    t0 = t[max(flowing[0] - 1, 0)]
    use = t >= t0 + start_fraction * (t[-1] - t0)
    method = "steady"
    if use.sum() < 3:
        use, method = t >= t0, "short"
    if use.sum() < 2:
        return {"rate_kg_s": 0.0, "r2": 0.0, "window_s": [float(t0), float(t[-1])], "method": "short"}
    slope, icpt = np.polyfit(t[use], m[use], 1)
    resid = m[use] - (slope * t[use] + icpt)
    ss = np.sum((m[use] - m[use].mean()) ** 2)
    return {"rate_kg_s": float(slope), "r2": float(1 - np.sum(resid ** 2) / ss) if ss > 0 else 0.0,
            "window_s": [float(t[use][0]), float(t[use][-1])], "method": method}


def capacity(flight_d, shaft_d, pitch, rpm, bulk_density):
    """Volumetric capacity [kg/s] = swept annulus per turn x turns per second x bulk density (SI units)."""
    return np.pi / 4 * (flight_d ** 2 - shaft_d ** 2) * pitch * rpm / 60.0 * bulk_density
