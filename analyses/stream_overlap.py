"""How replayable is a stream record? Carry every kernel recorded before kernel j (within WINDOW_S) ballistically
(physics.stream.ballistic) to j's record time: the share of kernels that then overlap one of them by more than
physics.stream.OVERLAP_TOL of a radius, and the median depth [share of the smaller radius]. A kernel still pushed
by others when it was recorded flies differently in the replay, where those others are missing, and runs into the
path of the next ones, which must then wait (yade_scripts/pile.py); a record of kernels in free fall scores near 0.

    python3 -m analyses.stream_overlap [--stream FILE] [--config PATH] [--out FILE]
"""
from pathlib import Path

import numpy as np

from analyses.common import main_of
from core import layout
from physics import stream

OUT = Path("table4") / "stream_overlap.txt"
WINDOW_S = 0.06                 # [s] how far back the earlier kernels are carried from
STREAMS = ("stream_450_t2_tube_end", "stream_450_t2")      # under table4/: the tube's end rule, the record plane


def overlaps(rec, g=9.81):
    """(share of kernels overlapping an earlier one carried to their record time, median depth / radius) of a record."""
    t, radii = rec["t_s"], rec["template"][:, 3]
    small = np.minimum(radii[:, None], radii[None, :])
    depths = []
    for j in range(len(t)):
        worst = 0.0
        for i in np.flatnonzero((t < t[j] - 1e-9) & (t > t[j] - WINDOW_S)):
            m, _ = stream.ballistic(rec["members"][i], radii, rec["vel"][i], rec["angvel"][i], t[j] - t[i], g)
            d = np.linalg.norm(m[:, None, :] - rec["members"][j][None, :, :], axis=2)
            worst = max(worst, float(((radii[:, None] + radii[None, :] - d) / small).max()))
        if worst > stream.OVERLAP_TOL:
            depths.append(worst)
    return len(depths) / len(t), float(np.median(depths)) if depths else 0.0


def report(cfg, args):
    """The analysis' text (module doc)."""
    files = [args.stream] if args.stream else [layout.reference_dir(cfg) / "table4" / n / "stream.npz" for n in STREAMS]
    lines = []
    for f in map(Path, files):
        rec = stream.load(f)
        share, depth = overlaps(rec, cfg["numerics"]["gravity_m_s2"])
        lines.append(f"{f.parent.name}/{f.name}: {len(rec['t_s'])} kernels, {stream.rate(rec):.3f} kg/s; "
                     f"{share:.1%} overlap an earlier one carried ballistically (median depth {depth:.2f} of a radius)")
    return "\n".join(lines)


main = main_of("analyses.stream_overlap", __doc__, OUT, report,
               options=(("--stream", "a stream.npz (default: the committed 450 rpm streams)"),))


if __name__ == "__main__":
    main()
