"""`./study validate-set`: the full-size auger across the two-fidelity calibration's set (its band of
mass flows against the lab's), at the points calibrate_mf.summary chose when the calibration ended
(calibrate.json "validation_points"):

- table2: the paper's Table 2 optimum ([paper_dem] optimum), shown beside the set, not in its band;
- lo_<f>, hi_<f>: the set's sample points with the smallest and the largest value of its least
  identified factor f (the widest set interval as a share of the factor's bounds);
- nearest: the set-check point whose measured full-size angles lie nearest both lab targets (the
  smallest largest |measured - lab| / sqrt(lab sd^2 + seed sd^2), doe.validate's rule), else the
  sample point nearest the set's median.

Runs auger_<tag>_<rpm> at each point and speed: mass flow only (core.params.mass_flow_only), the
corn-steel friction from the point's corn-acrylic friction (steel_from_acrylic), the design seed, the
profile's density, under results/<profile>/calibrate_mf/validation/, kept in the campaign folder as
they finish (doe.keeper) so the validation resumes on a new machine.
"""
from typing import Any, Mapping, Sequence

import pandas as pd

from core.config import Config
from core.names import FACTORS
from core.params import mass_flow_only, steel_from_acrylic
from core.problem import CalibrationProblem
from doe.validate import worst_z
from postproc.validation import speeds
from postproc.validation_set import TABLE2, run_name

NEAREST = "nearest"
RULE = ("the full-size auger at the paper's Table 2 optimum and at points of the final full-size set: the two "
        "ends of its least identified factor and the set-check point nearest both lab targets; the band is "
        "over the set's points (Table 2 apart)")


def least_identified(set_size: Mapping[str, Any]) -> str:
    """The factor whose set interval is the widest share of its bounds (set_size "frac")."""
    return max(FACTORS, key=lambda f: set_size["frac"][f])


def choose(kept: pd.DataFrame, set_size: Mapping[str, Any], checked: Sequence[Mapping[str, Any]],
           problem: CalibrationProblem, table2: Mapping[str, float]) -> dict[str, dict[str, float]]:
    """{tag: {factor: value}} of the validation points (module doc); kept: the set's sample (factor
    columns), checked: the set check's points (factors and measured angles). An empty set gives
    Table 2 alone."""
    points = {TABLE2: {f: float(table2[f]) for f in FACTORS}}
    if kept.empty:
        return points
    f = least_identified(set_size)
    for tag, i in ((f"lo_{f}", kept[f].idxmin()), (f"hi_{f}", kept[f].idxmax())):
        points[tag] = {k: float(kept.loc[i, k]) for k in FACTORS}
    if checked:
        best = min(checked, key=lambda p: worst_z(problem.targets, problem.seed_sd, p))
    else:
        unit = (kept[list(FACTORS)] - kept[list(FACTORS)].median()) / (kept[list(FACTORS)].std() + 1e-12)
        best = kept.loc[(unit ** 2).sum(axis=1).idxmin()]
    points[NEAREST] = {k: float(best[k]) for k in FACTORS}
    return points


def specs(cfg: Config, profile: str, shape: int, points: Mapping[str, Mapping[str, float]],
          density: float | None) -> dict[str, tuple[str, dict[str, Any]]]:
    """{run name: ("auger", explicit parameters)}: every point at every speed of [lab] mass_flow_kg_s."""
    base = {"profile": profile, "shape": int(shape), "seed": int(cfg["doe"]["seed"]), **mass_flow_only(cfg),
            **({} if density is None else {"density_kg_m3": density})}
    return {run_name(tag, rpm): ("auger", {**base, **p, **steel_from_acrylic(cfg, p["ca_stat"], p["ca_roll"]),
                                           "rpm": float(rpm)})
            for tag, p in points.items() for rpm in speeds(cfg)}
