"""Report figures (PNG, Agg): one function per figure; each takes its data and an output path
and returns the path. Lengths in mm, angles in deg, masses in kg, times in s. Our values are
solid lines, bars or filled markers; lab values are dashed black and paper values dotted grey
reference lines, drawn beside ours, never in their place.
"""
import re
import string
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

OURS = "tab:blue"
LAB = {"color": "black", "ls": "--", "lw": 1.2}
PAPER = {"color": "tab:gray", "ls": ":", "lw": 1.8}
PAPER_FIG = {"bucket": 6, "anchor": 7}
MSE_LABEL = {"bucket": "bucket AOR MSE, eq. 1 (mm²)", "anchor": "anchor AOR MSE, eq. 2 (deg²)"}
ERROR_LABEL = {"bucket": "mean height error (mm)", "anchor": "mean angle error (deg)"}
PROFILE_ROWS = (("pred_mse_mm2", "bucket MSE (mm²)"), ("pred_mse_deg2", "anchor MSE (deg²)"),
                ("D", "desirability D (-)"))
SIDES = ("+x", "+y", "−x", "−y")    # anchor positions 1-4 (measure.angles.SIDES)


def save(fig, path):
    """Write `fig` as a PNG at `path`, close it and return the Path."""
    path = Path(path)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def shape_name(shape):
    """'1-sphere', '2-spheres', ... (the paper's names of the clump shapes)."""
    return f"{int(shape)}-sphere" + ("s" if int(shape) > 1 else "")


def _panels(n, width=4.2, height=3.4, **kw):
    """Figure with n side-by-side axes (a flat array)."""
    fig, axes = plt.subplots(1, n, figsize=(width * n, height), squeeze=False, layout="constrained", **kw)
    return fig, axes[0]


def mse_by_shape(errors, test, path):
    """Figs. 6/7: MSE per design point, one panel per shape (rows of analysis/mse.csv for one test)."""
    shapes = sorted(errors["shape"].unique())
    fig, axes = _panels(len(shapes), sharey=True)
    for ax, shape, letter in zip(axes, shapes, string.ascii_lowercase):
        g = errors[errors["shape"] == shape].sort_values("point")
        ax.bar(g["point"].astype(str), g["mse"], color=OURS)
        ax.set(title=f"({letter}) {shape_name(shape)}", xlabel="design point")
        ax.tick_params(axis="x", labelrotation=90)
    axes[0].set_ylabel(MSE_LABEL[test])
    fig.suptitle(f"{test.capitalize()} AOR test: MSE per DEM run (cf. paper Fig. {PAPER_FIG[test]})")
    return save(fig, path)


def error_percentiles(shapes, refs, path):
    """Fig. 8: percentiles of the mean error per shape (analysis/shapes.csv);
    refs {test: (value, label)}: the lab band drawn as a reference line."""
    fig, axes = _panels(2)
    for ax, test, letter in zip(axes, ("bucket", "anchor"), "ab"):
        cols = [c for c in shapes.columns if re.fullmatch(rf"{test}_p\d+", c)]
        pct = [int(c.rsplit("p", 1)[1]) for c in cols]
        for _, row in shapes.iterrows():
            best = " (best)" if row.get("best", False) else ""
            ax.plot(pct, row[cols].to_numpy(float), marker="o", label=shape_name(row["shape"]) + best)
        value, label = refs[test]
        ax.axhline(value, **LAB, label=label)
        ax.set(title=f"({letter}) {test} AOR test", xlabel="percentile (%)", ylabel=ERROR_LABEL[test])
        ax.legend(fontsize=8)
    fig.suptitle("Percentiles of the mean error over the design points (cf. paper Fig. 8)")
    return save(fig, path)


def prediction_profiles(profiles, optimum, paper_optimum, path):
    """Fig. 9: meta-model predictions and desirability along each factor (analysis/profiles.csv),
    our optimum (solid red) and the paper's Table 2 values (dotted grey)."""
    factors = list(optimum)
    fig, axes = plt.subplots(len(PROFILE_ROWS), len(factors), figsize=(3.2 * len(factors), 2.4 * len(PROFILE_ROWS)),
                             sharex="col", sharey="row", squeeze=False, layout="constrained")
    for j, f in enumerate(factors):
        g = profiles[profiles["factor"] == f].sort_values(f)
        for i, (col, label) in enumerate(PROFILE_ROWS):
            ax = axes[i, j]
            ax.plot(g[f], g[col], color=OURS)
            ax.axvline(optimum[f], color="tab:red", lw=1.2, label="our optimum")
            ax.axvline(paper_optimum[f], **PAPER, label="paper Table 2")
        axes[-1, j].set_xlabel(f"{f} (-)")
    for ax, (_, label) in zip(axes[:, 0], PROFILE_ROWS):
        ax.set_ylabel(label)
    axes[-1, 0].set_ylim(0.0, 1.05)
    axes[0, -1].legend(fontsize=8)
    fig.suptitle("Meta-model prediction profiles through the optimum (cf. paper Fig. 9)")
    return save(fig, path)


def bucket_profile(profile, entry, path):
    """Verification bucket run: free-surface height along the bucket (profile.csv: x_mm, h_sim_mm,
    h_lab_mm) against the lab profile; entry: validation.json verification.bucket."""
    fig, (ax,) = _panels(1, width=6.0)
    ax.plot(profile["x_mm"], profile["h_sim_mm"], color=OURS, marker=".", label=f"ours, AOR {entry['aor_deg']:.1f}°")
    ax.plot(profile["x_mm"], profile["h_lab_mm"], **LAB,
            label=f"lab, AOR {entry['lab_deg']:.1f} ± {entry['lab_sd_deg']:.1f}°")
    ax.plot([], [], **PAPER, label=f"paper DEM AOR {entry['paper_dem_deg']:.1f}° (no profile given)")
    ax.set(xlabel="distance from the back wall (mm)", ylabel="grain height (mm)", ylim=(0, None),
           title="Bucket AOR test at the optimum: height profile")
    ax.legend(fontsize=8)
    return save(fig, path)


def anchor_heap(centers_mm, radii_mm, entry, path):
    """Verification anchor run: side views (x-z, y-z) of the heap's spheres [mm] drawn to scale,
    with the four measured angles; entry: validation.json verification.anchor."""
    floor, z_hi = np.min(centers_mm[:, 2] - radii_mm), np.max(centers_mm[:, 2] + radii_mm)
    zlim = (floor - 0.05 * (z_hi - floor), z_hi + 0.4 * (z_hi - floor))      # headroom for the labels
    width = max(np.ptp(centers_mm[:, 0]), np.ptp(centers_mm[:, 1])) + 2 * radii_mm.max()
    fig, axes = _panels(2, width=5.0, height=4.3 * (zlim[1] - zlim[0]) / width + 1.0, sharey=True)
    a = entry["aor_positions_deg"]
    for k, ax in enumerate(axes):
        pos, neg = k, k + 2
        ax.add_collection(EllipseCollection(2 * radii_mm, 2 * radii_mm, 0.0, units="xy", offsets=centers_mm[:, [k, 2]],
                                            offset_transform=ax.transData, facecolors=OURS, alpha=0.5))
        ax.axhline(floor, color="0.3", lw=1)
        for side, x_text, align in ((neg, 0.02, "left"), (pos, 0.98, "right")):
            ax.text(x_text, 0.95, f"pos {side + 1} ({SIDES[side]}): {a[side]:.1f}°", transform=ax.transAxes,
                    ha=align, va="top", fontsize=9)
        ax.set(xlabel=f"{'xy'[k]} (mm)", ylim=zlim, aspect="equal")
        ax.autoscale_view(scaley=False)
    axes[0].set_ylabel("z (mm)")
    fig.suptitle(f"Anchor heap at the optimum: ours {entry['aor_deg']:.1f}° (mean of 4), "
                 f"lab {entry['lab_deg']:.1f} ± {entry['lab_sd_deg']:.1f}°, paper DEM {entry['paper_dem_deg']:.1f}°")
    return save(fig, path)


def auger_mass(series, path):
    """Auger: discharged mass against time per rpm with our fitted slope over fit_window_s and the
    lab mass flow as a dashed line through the same point. series {rpm: {mass_series [[t_s, kg]],
    mass_flow_kg_s, fit_window_s, lab_kg_s}}."""
    fig, axes = _panels(len(series))
    for ax, (rpm, s) in zip(axes, series.items()):
        t, m = np.asarray(s["mass_series"], float).T
        t0, t1 = s["fit_window_s"]
        win = (t >= t0) & (t <= t1)
        rate, tw = s["mass_flow_kg_s"], np.array([t0, t1])
        m_mid = np.mean(m[win] - rate * t[win]) + rate * tw.mean()    # our fitted line at the window centre
        ax.plot(t, m, color=OURS, marker=".", label="ours")
        ax.axvspan(t0, t1, color="0.92", label="fit window")
        ax.plot(tw, m_mid + rate * (tw - tw.mean()), color="tab:red", label=f"our fit {rate:.3f} kg/s")
        ax.plot(tw, m_mid + s["lab_kg_s"] * (tw - tw.mean()), **LAB, label=f"lab slope {s['lab_kg_s']:.2f} kg/s")
        ax.set(title=f"{rpm} rpm", xlabel="time (s)", ylabel="discharged mass (kg)")
        ax.legend(fontsize=8)
    fig.suptitle("Grain auger: mass discharged onto the plate")
    return save(fig, path)


def pile_profiles(piles, path):
    """Auger piles on the plate: side-view radial profiles per rpm, one curve per pile.
    piles {rpm: {label: (radius_mm, height_mm)}}."""
    fig, axes = _panels(len(piles), sharey=True)
    for ax, (rpm, curves) in zip(axes, piles.items()):
        for label, (r, h) in curves.items():
            ax.plot(r, h, marker=".", label=label)
        ax.set(title=f"{rpm} rpm", xlabel="distance from the pile axis (mm)", ylim=(0, None))
        ax.legend(fontsize=8)
    axes[0].set_ylabel("pile height above the plate (mm)")
    fig.suptitle("Grain auger: pile shapes on the steel plate (highest point per ring)")
    return save(fig, path)


def table4_piles(piles, path):
    """Table 4's piles as the camera sees them: one panel per speed and mass, each pile's four side silhouettes
    (height above the plate against distance from the apex) with their fitted flanks, and a line at the lab's
    angle through the middle of the fitted flanks. piles: postproc.table4.silhouettes."""
    cells = sorted({(p["rpm"], p["mass_kg"]) for p in piles}, key=lambda c: (float(c[0]), c[1]))
    sets = sorted({p["set"] for p in piles})
    name = lambda pile: f"seed {pile['seed']}" if len(sets) == 1 else f"{pile['set']}, seed {pile['seed']}"
    fig, axes = _panels(len(cells), width=5.0, sharey=True)
    for ax, (rpm, mass) in zip(axes, cells):
        group = [p for p in piles if (p["rpm"], p["mass_kg"]) == (rpm, mass)]
        mid = []
        for k, pile in enumerate(group):
            for j, fit in enumerate(pile["sides"]):
                s, used = fit["s"] * 1e3, fit["used"]
                ax.plot(s, fit["h"] * 1e3, color=f"C{k}", lw=0.8, alpha=0.6,
                        label=f"{name(pile)}: silhouettes" if j == 0 else None)
                ax.plot(s[used], (fit["slope"] * fit["s"][used] + fit["intercept"]) * 1e3, color=f"C{k}", lw=2,
                        label=f"{name(pile)}: flanks, {pile['aor_deg']:.1f}°" if j == 0 else None)
                mid.append((s[used].mean(), (fit["slope"] * fit["s"][used].mean() + fit["intercept"]) * 1e3))
        (s0, h0), lab = np.mean(mid, axis=0), group[0]["lab_deg"]
        run = np.array([-1.0, 1.0]) * 0.9 * h0 / np.tan(np.radians(lab))         # [mm] along the plate
        ax.plot(s0 + run, h0 - run * np.tan(np.radians(lab)), **LAB, label=f"lab {lab}°")
        ax.set(title=f"{rpm} rpm, {mass:g} kg (the paper's DEM {group[0]['paper_dem_deg']}°)",
               xlabel="distance from the apex (mm)", ylim=(0, None), xlim=(0, None))
        ax.legend(fontsize=8)
    axes[0].set_ylabel("height above the plate (mm)")
    fig.suptitle("Table 4: our piles' side silhouettes and fitted flanks beside the lab's angle"
                 + (f"\nat {sets[0]}" if len(sets) == 1 else ""))
    return save(fig, path)


def calibrated_pairs(sample, bounds, optimum, path):
    """2-D projections of the calibrated set (analysis/calibrated_set.csv) over the bounds, with the
    desirability optimum marked."""
    factors = list(bounds)
    n = len(factors)
    fig, axes = plt.subplots(n, n, figsize=(2.3 * n, 2.3 * n), layout="constrained", squeeze=False)
    for i, fy in enumerate(factors):
        for j, fx in enumerate(factors):
            ax = axes[i, j]
            if i == j:
                ax.hist(sample[fx], bins=20, range=bounds[fx], color=OURS)
                ax.axvline(optimum[fx], color="tab:red")
            else:
                ax.scatter(sample[fx], sample[fy], s=2, color=OURS, alpha=0.4)
                ax.plot(optimum[fx], optimum[fy], "*", color="tab:red", ms=10)
                ax.set(xlim=bounds[fx], ylim=bounds[fy])
            if i == n - 1:
                ax.set_xlabel(fx)
            if j == 0:
                ax.set_ylabel(fy)
    fig.suptitle(f"Calibrated set: {len(sample)} parameter sets matching both lab angles (red: desirability optimum)")
    return save(fig, path)


def calibrate_rounds(rounds, bounds, lhs_set, path):
    """./study calibrate's convergence: per factor, the calibrated set's [2.5 %, 97.5 %] interval against
    the points run (calibrate/rounds.csv), beside the Latin hypercube's interval (lhs_set: {"lo", "hi"}
    per factor, or None) as a band."""
    fig, axes = _panels(len(bounds), width=3.2, height=3.0)
    for ax, f in zip(axes, bounds):
        ax.fill_between(rounds["points"], rounds[f"{f}_lo"], rounds[f"{f}_hi"], color=OURS, alpha=0.35, step="post",
                        label="sequential")
        ax.plot(rounds["points"], rounds[f"{f}_lo"], "o-", color=OURS, ms=3, drawstyle="steps-post")
        ax.plot(rounds["points"], rounds[f"{f}_hi"], "o-", color=OURS, ms=3, drawstyle="steps-post")
        if lhs_set:
            ax.axhspan(lhs_set["lo"][f], lhs_set["hi"][f], color="tab:gray", alpha=0.25, label="Latin hypercube")
        ax.set(title=f, xlabel="design points run", ylim=bounds[f])
    axes[0].set_ylabel("calibrated set, 2.5-97.5 %")
    axes[0].legend(fontsize=8)
    fig.suptitle("Sequential calibration: the calibrated set per factor, round by round")
    return save(fig, path)


def pareto_front(front, design, optimum_mse, path):
    """Pareto front of the two MSE surrogates (analysis/pareto.csv) with the design points' observed
    MSEs and the desirability optimum's predicted MSEs."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2), layout="constrained")
    ax.plot(front["bucket_mse_mm2"], front["anchor_mse_deg2"], "-", color=OURS, label="Pareto front (surrogates)")
    ax.plot(design["bucket"], design["anchor"], "o", mfc="none", color="black", label="design points (observed)")
    if all(v is not None for v in optimum_mse):
        ax.plot(*optimum_mse, "*", color="tab:red", ms=12, label="desirability optimum (predicted)")
    ax.set(xlabel=MSE_LABEL["bucket"], ylabel=MSE_LABEL["anchor"], title="Bucket MSE against anchor MSE")
    ax.legend(fontsize=8)
    return save(fig, path)


def mass_flow_band(doc, path):
    """Full-size auger across the calibrated set: mass flow [kg/s] against speed [rpm], our points and
    band (min-max) beside the lab (mean +- sd), the paper's EDEM, Table 2 run by us and the committed
    LIGGGHTS twins. doc: validation_set.json (postproc.validation_set)."""
    fig, ax = plt.subplots(figsize=(5.6, 4.0), layout="constrained")
    rpms = sorted(doc["speeds"], key=float)
    x = np.array([float(r) for r in rpms])
    w = 0.04 * (x.max() - x.min() if len(x) > 1 else x[0])
    for k, (rpm, s) in enumerate((r, doc["speeds"][r]) for r in rpms):
        first = k == 0
        if s["band"]:
            ax.fill_between([x[k] - w, x[k] + w], s["band"]["min"], s["band"]["max"], color=OURS, alpha=0.25,
                            label="our band (set's points)" if first else None)
        ours = [v for t, v in s["flows_kg_s"].items() if t != "table2"]
        ax.plot([x[k]] * len(ours), ours, "o", color=OURS, label="ours, points of the set" if first else None)
        if s["table2_kg_s"] is not None:
            ax.plot(x[k] + 1.5 * w, s["table2_kg_s"], "D", mfc="none", color=OURS, label="ours at Table 2" if first else None)
        ax.errorbar(x[k] - 1.5 * w, s["lab_kg_s"], yerr=s["lab_sd_kg_s"], fmt="s", color="black", capsize=4,
                    label="lab (mean +- sd)" if first else None)
        ax.plot(x[k] - 2.5 * w, s["paper_dem_kg_s"], "^", color=PAPER["color"], label="paper's EDEM" if first else None)
        twin = s.get("liggghts")
        if twin:
            ax.errorbar(x[k] + 2.5 * w, twin["mass_flow_kg_s"], yerr=twin["sd_kg_s"] or 0.0, fmt="x", color="tab:green",
                        capsize=3, label="LIGGGHTS twins (Table 2)" if first else None)
    ax.set(xticks=x, xticklabels=rpms, xlabel="screw speed (rpm)", ylabel="steady mass flow (kg/s)",
           title="Full-size auger across the calibrated set")
    ax.legend(fontsize=8)
    return save(fig, path)
