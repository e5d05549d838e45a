"""The calibration problem: factor bounds, lab targets, seed-to-seed sd, seed and the band factor K,
frozen and passed whole to the calibrations (postproc.calibrated_set, doe.sequential, doe.multifidelity,
doe.calibrate, doe.calibrate_mf). Factors in their own units (friction coefficients, -), responses,
targets and sds in response units (deg for the angles of repose)."""
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from core.names import FACTORS, TESTS

K = 2.0                     # band half-width in combined sd: the one band factor of the study
RESPONSE = {test: f"{test}_aor_deg" for test in TESTS}     # the response each calibration test measures


def targets(cfg: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """{response: (lab mean, lab sd)} [deg] of the two angles."""
    lab = cfg["lab"]
    return {RESPONSE[t]: (lab[f"{t}_aor_deg"], lab[f"{t}_aor_sd_deg"]) for t in TESTS}


def bounds(cfg: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """{factor: (low, high)} of the design space (doe.bounds)."""
    return {f: (cfg["doe"]["bounds"][f][0], cfg["doe"]["bounds"][f][1]) for f in FACTORS}


@dataclass(frozen=True)
class CalibrationProblem:
    """bounds {factor: (lo, hi)}; targets {response: (lab mean, lab sd)}; seed_sd {response: seed-to-seed
    sd}; seed: seeds everything random of one call (rounds derive theirs, doe.sequential.round_seed);
    k: a response matches within lab +- k sqrt(lab_sd^2 + seed_sd^2); warp: the input warp exponent of the
    calibrations' GPs (postproc.surrogates.GPSurrogate; 1 = none)."""
    bounds: Mapping[str, tuple[float, float]]
    targets: Mapping[str, tuple[float, float]]
    seed_sd: Mapping[str, float]
    seed: int
    k: float = K
    warp: float = 1.0

    @classmethod
    def of(cls, cfg: Mapping[str, Any], seed_sd: Mapping[str, float]) -> "CalibrationProblem":
        """The study's problem: the config's bounds, lab targets, doe.seed and analysis.gp_warp, with `seed_sd`."""
        return cls(bounds(cfg), targets(cfg), dict(seed_sd), cfg["doe"]["seed"], warp=cfg["analysis"]["gp_warp"])

    def reseeded(self, seed: int) -> "CalibrationProblem":
        """The same problem seeded `seed`."""
        return replace(self, seed=seed)

    @property
    def factors(self) -> list[str]:
        return list(self.bounds)

    @property
    def responses(self) -> list[str]:
        return list(self.targets)

    def matches(self, measured: Mapping[str, Any]) -> np.ndarray:
        """(n,) True where every measured response {response: (n,)} lies within its band."""
        return np.all([np.abs(np.asarray(measured[r], dtype=float) - lab) <= self.k * np.hypot(lab_sd, self.seed_sd[r])
                       for r, (lab, lab_sd) in self.targets.items()], axis=0)
