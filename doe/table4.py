"""`./study table4`: paper Table 4 as a campaign of pile runs at one parameter set, resumable on a new
machine. At each speed of the lab's piles ([lab] pile_aor_deg keys) the full-size auger records its
steady outlet stream (keep_pile = "stream", at the rig's default seed), then the pile rig replays it onto the
steel plate (yade_scripts/pile.py) at `seeds` replay seeds, one pour per seed to the last of
rigs.pile.pile_masses_kg, the pile measured at each mass as poured. The piles whose stream is kept already
run beside the streams still to record (cli.table4), the others once those are kept.

The parameter set: "t2", the config's own friction (the paper's Table 2 optimum, its steel from [pairs]),
or a tag of the two-fidelity calibration's validation points (calibrate.json "validation_points",
doe.validate_set), whose corn-steel and corn-plate friction follow from its corn-acrylic friction
(core.params.steel_from_acrylic), as its auger runs.

Runs: results/<profile>/table4/validation/<name>, named stream_<rpm>_<tag> and pile_<rpm>_<tag>_seed<k>;
kept in the campaign folder (default reference/table4/) as they finish, and an unfinished pile run's latest
checkpoint as it is written (doe.keeper), so that a campaign stopped anywhere continues from the kept runs.
"""
from pathlib import Path
from typing import Any, Mapping, Sequence

from core import names
from core.config import Config
from core.schema import ConfigError
from core.params import child_input, steel_from_acrylic
from core.names import FACTORS
from doe import committed
from postproc.validation import speeds

TABLE2 = "t2"
Specs = dict[str, tuple[str, dict[str, Any]]]    # {run name: (rig, explicit parameters)}


def friction(cfg: Config, point: Mapping[str, float] | None) -> dict[str, float]:
    """Explicit friction of a parameter set: none for Table 2 (point None), else the point's factors
    and the steel friction derived from them."""
    if point is None:
        return {}
    return {**{f: float(point[f]) for f in FACTORS}, **steel_from_acrylic(cfg, point["ca_stat"], point["ca_roll"])}


def stream_name(rpm: str, tag: str) -> str:
    return f"stream_{float(rpm):g}_{tag}"


def pile_speeds(cfg: Config, asked: Sequence[str] = ()) -> list[str]:
    """The lab's pile speeds ([lab] pile_aor_deg keys, as text like "450") among `asked` (all if none);
    ConfigError naming them for a speed the lab has no pile at."""
    lab = speeds(cfg, "pile_aor_deg")
    bad = sorted(set(asked) - set(lab))
    if bad:
        raise ConfigError("--rpm", bad[0], f"one of {lab}")
    return [r for r in lab if not asked or r in asked]


def stream_specs(cfg: Config, profile: str, shape: int, tag: str, point: Mapping[str, float] | None,
                 density: float | None, rpms: Sequence[str] | None = None) -> Specs:
    """The auger runs that record the streams, one per speed (`rpms`, default the lab's pile speeds)."""
    base = {"profile": profile, "shape": int(shape), "keep_pile": "stream",
            **({} if density is None else {"density_kg_m3": density}), **friction(cfg, point)}
    return {stream_name(rpm, tag): ("auger", {**base, "rpm": float(rpm)})
            for rpm in rpms or speeds(cfg, "pile_aor_deg")}


def pile_specs(cfg: Config, profile: str, shape: int, tag: str, point: Mapping[str, float] | None,
               density: float | None, seeds: int, campaign: str | Path, rpms: Sequence[str] | None = None) -> Specs:
    """The pile runs: each speed's kept stream (campaign/stream_<rpm>_<tag>/stream.npz) at seeds 1..`seeds`
    (`rpms`, default the lab's pile speeds)."""
    base = {"profile": profile, "shape": int(shape), **({} if density is None else {"density_kg_m3": density}),
            **friction(cfg, point)}
    return {f"pile_{float(rpm):g}_{tag}_seed{k}": (
        "pile", {**base, "seed": k, "stream_file": str(Path(campaign) / stream_name(rpm, tag) / names.STREAM_NPZ)})
        for rpm in rpms or speeds(cfg, "pile_aor_deg") for k in range(1, seeds + 1)}


def kept_streams(cfg: Config, streams: Specs, campaign: str | Path) -> set[str]:
    """The names of `streams` whose run is kept, finished and current, in the campaign folder under that name."""
    found = committed.finished_runs(cfg, campaign)
    return {n for n, (rig, ex) in streams.items()
            if found.get(committed.run_key(child_input(cfg, rig, ex, n))) == Path(campaign) / n}
