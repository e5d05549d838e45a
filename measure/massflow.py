"""Steady-state mass flow from a discharged-mass series (§Grain auger test:
the lab sampled the scale at 4 Hz and fitted the steady part linearly).

Steady-state rule (STEADY_RULE): on the 4 Hz series, the mean rate over the
last `window_s` is within `tol` of the mean rate over the window before it
(both > 0); the flow is then fitted from the start of those two windows to the
end of the series. A run stops there (yade_scripts/auger.py) or at its time cap,
in which case the fit is over the last two windows and marked "not_steady".
"""
import numpy as np

STEADY_RULE = ("steady when the rate over the last {w:g} s is within {tol:.0%} of the rate over the "
               "{w:g} s before it; fitted from the start of those two windows")
RULE_WINDOW_S = 0.25    # [s] `refits`: the steady rule over shorter windows than the config's 0.5 s
LAST_S = 0.5            # [s] `refits`: the span of the last-window-only fit
REFIT_KEYS = (f"flow_rule_{RULE_WINDOW_S:g}s_kg_s", f"flow_last_{LAST_S:g}s_kg_s")


def resample(t, m, hz):
    """The series (t [s], m [kg]) read at `hz` like the lab scale (last value at or before each tick)."""
    t, m = np.asarray(t, float), np.asarray(m, float)
    ticks = np.arange(t[0], t[-1] + 1e-12, 1.0 / hz)
    idx = np.searchsorted(t, ticks + 1e-12, side="right") - 1
    return ticks, m[idx]


def steady_since(t, m, window_s, tol):
    """Start [s] of the first two consecutive windows of `window_s` [s] whose mean rates agree
    within `tol` (a fraction) on the series (t [s], m [kg]), or None (module doc)."""
    t, m = np.asarray(t, float), np.asarray(m, float)
    for k in range(len(t)):
        t_end = t[k]
        if t_end - 2 * window_s < t[0] - 1e-9:
            continue
        m0, m1 = np.interp([t_end - 2 * window_s, t_end - window_s], t, m)
        before, last = (m1 - m0) / window_s, (m[k] - m1) / window_s
        if last > 0 and before > 0 and abs(last - before) <= tol * last:
            return float(t_end - 2 * window_s)
    return None


def steady_rate(t, m, window_s, tol):
    """Slope [kg/s] of a least-squares line over the steady part of m(t) (module doc), its R2,
    window [s] and method: "steady", "not_steady" (the last two windows, the rule never held),
    "short" (under 3 samples in the window) or "none" (nothing discharged: rate 0)."""
    t, m = np.asarray(t, float), np.asarray(m, float)
    if not (m > 0).any():
        return {"rate_kg_s": 0.0, "r2": 0.0, "window_s": [float(t[0]), float(t[-1])], "method": "none"}
    start = steady_since(t, m, window_s, tol)
    method = "steady" if start is not None else "not_steady"
    if start is None:
        start = t[-1] - 2 * window_s
    use = t >= start - 1e-9
    if use.sum() < 3:
        method, use = "short", t >= t[max(np.flatnonzero(m > 0)[0] - 1, 0)]
    if use.sum() < 2:
        return {"rate_kg_s": 0.0, "r2": 0.0, "window_s": [float(t[0]), float(t[-1])], "method": "short"}
    return {**line_rate(t[use], m[use]), "method": method}


def line_rate(t, m):
    """Slope [kg/s], R2 and span [s] of a least-squares line through the samples (t [s], m [kg])."""
    slope, icpt = np.polyfit(t, m, 1)
    resid = m - (slope * t + icpt)
    ss = np.sum((m - m.mean()) ** 2)
    return {"rate_kg_s": float(slope), "r2": float(1 - np.sum(resid ** 2) / ss) if ss > 0 else 0.0,
            "window_s": [float(t[0]), float(t[-1])]}


def refits(series, tol):
    """The fit window as an assumption: the 4 Hz series [[t s, m kg], ...] fitted two other ways [kg/s],
    {REFIT_KEYS[0]: the steady rule over RULE_WINDOW_S windows at tolerance `tol` (noisier windows: None
    when the rule never holds), REFIT_KEYS[1]: a line over the last LAST_S alone (no transient left)}."""
    t, m = (np.asarray(col, float) for col in zip(*series))
    rule = steady_rate(t, m, RULE_WINDOW_S, tol)
    last = t >= t[-1] - LAST_S - 1e-9
    return {REFIT_KEYS[0]: rule["rate_kg_s"] if rule["method"] == "steady" else None,
            REFIT_KEYS[1]: line_rate(t[last], m[last])["rate_kg_s"]}


def capacity(flight_d, shaft_d, pitch, rpm, bulk_density):
    """Volumetric capacity [kg/s] = swept annulus per turn x turns per second x bulk density (SI units)."""
    return np.pi / 4 * (flight_d ** 2 - shaft_d ** 2) * pitch * rpm / 60.0 * bulk_density


def scale_fit(t, m, p):
    """The series (t [s], m [kg]) read at p["sample_hz"] like the lab scale (resample) and its steady fit
    (steady_rate under p["steady_window_s"] and p["steady_tol"]): (ticks, masses, fit); p: a run's parameters."""
    ticks, masses = resample(t, m, p["sample_hz"])
    return ticks, masses, steady_rate(ticks, masses, p["steady_window_s"], p["steady_tol"])


def flow_result(t, m, p, bulk_density):
    """The auger result's mass-flow part (both codes report it alike): the series (t [s], m [kg]
    cumulative discharged mass) read at p["sample_hz"], its steady rate under the rule of
    p["steady_window_s"] and p["steady_tol"], and the analytic capacity at `bulk_density` [kg/m3];
    p: the auger's run parameters (params.json)."""
    t_scale, m_scale, flow = scale_fit(t, m, p)
    cap = capacity(p["flight_diameter_mm"] * 1e-3, p["shaft_diameter_mm"] * 1e-3, p["pitch_mm"] * 1e-3, p["rpm"],
                   bulk_density)
    return {"rpm": p["rpm"], "mass_flow_kg_s": flow["rate_kg_s"], "mass_flow_r2": flow["r2"],
            "fit_window_s": flow["window_s"], "fit_method": flow["method"], "steady": flow["method"] == "steady",
            "steady_rule": STEADY_RULE.format(w=p["steady_window_s"], tol=p["steady_tol"]),
            "t_end_s": float(t[-1]), "mass_series": [[float(a), float(b)] for a, b in zip(t_scale, m_scale)],
            "mass_discharged_kg": float(m[-1]), "capacity_estimate_kg_s": cap,
            "capacity_bulk_density_kg_m3": bulk_density,
            "volumetric_efficiency": flow["rate_kg_s"] / cap if cap > 0 else None}
