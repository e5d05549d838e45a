"""The default run's wall-time budget, on any machine ([profiles.P] budget).

The budget holds on a machine whose reference run (`./study run-one bucket --profile <reference_profile>
--shape 2 --set seed=11`, Table 2's friction) takes at most `reference_cpu_s`. ./run_all.sh times that run
at the start of each invocation (`./study reference-run`, the chain's first step) and logs its cpu_s in
logs/wall.log; the cost then scales each invocation's wall time by the machine it ran on:

    wall at the reference [s] = sum over invocations of wall_i x reference_cpu_s / cpu_s of its reference run.

A CPU time counts a shared machine's contention too, as the runs' own cpu_s do: the ratio is taken within
one invocation, on the machine as it was then.
"""
from pathlib import Path
from typing import Any, Mapping

RIG, SHAPE, SEED = "bucket", 2, 11
EVENT = "reference-run"          # wall.log: '<invocation> <epoch s> reference-run cpu_s=<s>'


def command(budget: Mapping[str, Any]) -> str:
    """The reference run as a ./study command line."""
    return f"./study run-one {RIG} --profile {budget['reference_profile']} --shape {SHAPE} --set seed={SEED}"


def reference_cpu(lines: list[str]) -> dict[str, float]:
    """{invocation: cpu_s [s] of its reference run} of wall-log lines (the last one of each invocation)."""
    out = {}
    for line in sorted(lines, key=lambda ln: float(ln.split()[1])):
        run, _, *event = line.split()
        if event[:1] == [EVENT] and event[1:2] and event[1].startswith("cpu_s="):
            out[run] = float(event[1].removeprefix("cpu_s="))
    return out


def at_reference(spans: Mapping[str, float], refs: Mapping[str, float], budget: Mapping[str, Any]) -> dict[str, Any]:
    """summary.json cost.budget: {wall_h, stretch_wall_h, reference_cpu_s, reference_command, measured
    {invocation: cpu_s}, wall_s_at_reference (None unless every invocation timed its reference run),
    untimed (invocations without one), within, within_stretch (None when not known)}; spans {invocation: wall s}."""
    untimed = sorted(k for k in spans if k not in refs)
    scaled = None if untimed or not spans else \
        float(sum(w * budget["reference_cpu_s"] / refs[k] for k, w in spans.items()))
    return {"wall_h": budget["wall_h"], "stretch_wall_h": budget["stretch_wall_h"],
            "reference_cpu_s": budget["reference_cpu_s"], "reference_command": command(budget),
            "measured": {k: refs[k] for k in spans if k in refs}, "untimed": untimed,
            "wall_s_at_reference": scaled,
            "within": None if scaled is None else scaled <= 3600.0 * budget["wall_h"],
            "within_stretch": None if scaled is None else scaled <= 3600.0 * budget["stretch_wall_h"]}


def spans_of(lines: list[str]) -> dict[str, float]:
    """{invocation: wall s from its first to its last logged event} of wall-log lines."""
    spans: dict[str, tuple[float, float]] = {}
    for line in lines:
        run, epoch, *_ = line.split()
        lo, hi = spans.get(run, (float(epoch), float(epoch)))
        spans[run] = (min(lo, float(epoch)), max(hi, float(epoch)))
    return {k: hi - lo for k, (lo, hi) in spans.items()}


def read_lines(*logs: Path | None) -> list[str]:
    """The lines of the wall logs `logs` (None or missing ones skipped), each once."""
    return sorted({ln for p in logs if p is not None and Path(p).is_file()
                   for ln in Path(p).read_text().splitlines() if ln.strip()})
