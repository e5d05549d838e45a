"""Is the replay faithful? Piles of the pile rig (yade_scripts/pile.py: the auger's recorded stream replayed) against
piles of the full auger (keep_pile = "yes"), at a mass both can afford (issue 37: 3 kg, 2 seeds each, the replay's
plate where the auger's is: --set plate_drop_mm=150):

1. the stream delivered under the outlet: each run's steady rate [kg/s] of the same quantity, the replay's mass
   inserted at the record plane (inserted_series) and the auger's mass past the outlet (the same kernels a few mm
   apart; the auger does not record the mass on its plate against time), both by the auger's steady rule
   (measure.massflow); the rigs' means, seed sd and their difference in the auger's seed sd; beside, the replay's rate of
   mass on the plate (landed kernels: it lags the stream while the pile's flanks run);
2. the pile's height profile h(r) [mm] on RING_MM rings about each pile's own centre (measure.surface.radial_surface;
   floor: the plate, the lowest sphere's bottom), each auger pile against the replay's pile nearest its mass on the
   plate; per ring the rigs' means and |difference| / pooled sd (the seed variances pooled by their degrees of
   freedom: a rig with one run adds none), out to the smaller mean base radius. Even two rigs that agree see some
   rings beyond AGREE pooled sd by chance (|t| > AGREE / sqrt(1/n_a + 1/n_b) on n_a + n_b - 2 degrees of freedom:
   with 2 seeds each, 18 % of rings): the replay is faithful where no more rings are beyond than the 95th
   percentile of that chance count (binomial; rings taken as independent). At least 2 runs of one rig and 1 of
   the other are needed.

A run folder's pile snapshot: pile_<mass>.npz (doe.committed.compact_particles: a committed run) or pile_<mass>.vtk.

    python3 -m analyses.pile_ab [--replay GLOB] [--auger GLOB] [--config PATH] [--out FILE]
"""
from pathlib import Path

import numpy as np
from scipy import stats

from analyses.common import main_of, runs as study_runs
from core import layout, names
from core.jsonio import read_json
from measure import massflow, surface
from postproc.report_data import particles

AB = Path("table4") / "ab_450_t2"
OUT = AB / "pile_ab.txt"
RING_MM = 10.0
AGREE = 2.0                # rings within this many pooled sd


def spheres(run, name):
    """(centres (n, 3), radii (n,)) [m] of the pile snapshot `name` (pile_<mass>) of a run folder."""
    npz = run / f"{name}.npz"
    return particles(npz if npz.is_file() else run / f"{name}.vtk")


def profile(c, r, n_rings):
    """h(r) [mm] on n_rings rings of RING_MM about the pile's mass-weighted centre, above the lowest sphere's bottom."""
    axis = np.average(c[:, :2], axis=0, weights=r ** 3)
    edges = np.arange(n_rings + 1) * RING_MM * 1e-3
    return 1e3 * surface.radial_surface(c, r, axis, edges, float((c[:, 2] - r).min()))


def piles(cfg, pattern):
    """[(run folder, result, {mass: pile record})] of the finished runs of the study's material matching `pattern`."""
    out = []
    for d in study_runs(cfg, pattern):
        r = read_json(d / names.RESULT)
        out.append((d, r, {k: v for k, v in r["piles"].items() if v.get("file")}))
    return out


def delivered(run, result):
    """Steady rate [kg/s] of a replay run's mass inserted (result inserted_series), read and fitted as the run's
    mass on the plate (its params.json sample_hz, steady_window_s, steady_tol)."""
    p = read_json(run / names.PARAMS)["params"]
    return massflow.scale_fit(*np.array(result["inserted_series"]).T, p)[2]["rate_kg_s"]


def pooled(a, b):
    """Pooled sd of two groups' values along axis 0: sum((n_i - 1) var_i) / sum(n_i - 1), a one-value group adding
    no degree of freedom (together at least 3 values)."""
    dof = [len(g) - 1 for g in (a, b)]
    return np.sqrt(sum(k * np.var(g, axis=0, ddof=1) for k, g in zip(dof, (a, b)) if k) / sum(dof))


def report(cfg, args):
    """The analysis' text (module doc)."""
    replay = piles(cfg, args.replay or layout.reference_dir(cfg) / AB / "replay_seed*")
    auger = piles(cfg, args.auger or layout.reference_dir(cfg) / AB / "auger_seed*")
    if min(len(replay), len(auger)) < 1 or len(replay) + len(auger) < 3:
        return f"not yet: {len(replay)} replay and {len(auger)} auger runs finished (2 of one and 1 of the other needed)"
    lines = ["1. the stream delivered under the outlet [kg/s] (replay: mass inserted; auger: mass past the outlet):"]
    flows = {"replay": np.array([delivered(d, r) for d, r, _ in replay]),
             "auger": np.array([r["mass_flow_kg_s"] for _, r, _ in auger])}
    for rig, runs in (("replay", replay), ("auger", auger)):
        lines.append(f"  {rig}: " + ", ".join(f"{d.name} {f:.3f}" for (d, _, _), f in zip(runs, flows[rig]))
                     + f"; mean {flows[rig].mean():.3f}, "
                     + (f"sd {flows[rig].std(ddof=1):.3f}" if len(runs) > 1 else "one run, no sd"))
    diff = flows["replay"].mean() - flows["auger"].mean()
    lines.append(f"  difference {diff:+.3f} kg/s ({diff / flows['auger'].mean():+.1%}) = " + (
        f"{diff / flows['auger'].std(ddof=1):+.1f} auger seed sd" if len(auger) > 1 else
        "? auger seed sd (one auger run)") + ": the replays deliver the one record, so their seeds differ by "
        "its turns and jitter only; the seed noise is the auger's")
    lines.append("  beside: the replay's mass on the plate, " + ", ".join(
        f"{d.name} {r['mass_flow_kg_s']:.3f}" for d, r, _ in replay) + " kg/s")
    target = np.mean([p["mass_kg"] for _, _, pl in auger for p in pl.values()])     # the auger runs' pile mass
    chosen = {rig: [(d, pl[min(pl, key=lambda k: abs(pl[k]["mass_kg"] - target))]) for d, _, pl in runs]
              for rig, runs in (("auger", auger), ("replay", replay))}
    n = int(np.ceil(max(p["base_radius_m"] for rig in chosen.values() for _, p in rig) * 1e3 / RING_MM)) + 1
    h = {rig: np.array([profile(*spheres(d, Path(p["file"]).stem), n) for d, p in runs]) for rig, runs in chosen.items()}
    reach = min(np.mean([p["base_radius_m"] for _, p in runs]) for runs in chosen.values()) * 1e3
    rings = int(reach // RING_MM)
    z = np.abs(h["replay"].mean(0) - h["auger"].mean(0))[:rings] / np.maximum(pooled(h["replay"], h["auger"])[:rings], 1e-9)
    lines.append(f"2. h(r) [mm] on {RING_MM:g} mm rings out to {reach:.0f} mm, at the pile masses on the plate "
                 + "; ".join(f"{rig} " + ", ".join(f"{p['mass_kg']:.2f}" for _, p in runs) + " kg"
                             for rig, runs in chosen.items()) + ":")
    lines.append("  r_mm  auger  replay  |diff|/pooled sd")
    for i in range(rings):
        lines.append(f"  {(i + 0.5) * RING_MM:4.0f}  {h['auger'][:, i].mean():5.1f}  {h['replay'][:, i].mean():6.1f}  {z[i]:5.2f}")
    worst, beyond = int(np.argmax(z)), int((z > AGREE).sum())
    na, nb = len(h["replay"]), len(h["auger"])
    p = 2 * stats.t.sf(AGREE / np.sqrt(1 / na + 1 / nb), na + nb - 2)      # chance a ring of agreeing rigs is beyond
    allowed = int(stats.binom.ppf(0.95, rings, p))
    lines.append(f"  {beyond} of {rings} rings beyond {AGREE:g} pooled sd (worst {z[worst]:.2f} at "
                 f"{(worst + 0.5) * RING_MM:.0f} mm); by chance {p:.0%} of rings, at most {allowed} of {rings} (95 %): "
                 "the replay is " + ("faithful" if beyond <= allowed else "NOT faithful"))
    return "\n".join(lines)


main = main_of("analyses.pile_ab", __doc__, OUT, report,
               options=(("--replay", "glob of the replay pile runs (default reference/table4/ab_450_t2/replay_seed*)"),
                        ("--auger", "glob of the auger pile runs (default reference/table4/ab_450_t2/auger_seed*)")))


if __name__ == "__main__":
    main()
