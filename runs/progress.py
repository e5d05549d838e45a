"""Progress of long work: runs done / total, elapsed time and the time left (ETA)."""
import math


def eta_s(elapsed: float, done: int, total: int, workers: int) -> float | None:
    """Seconds left [s] until `total` runs are done on `workers` parallel workers, `done` of them
    finished after `elapsed` s; None before the first one finishes. The runs are taken as equally
    long and started in waves of `workers`, so runs that run side by side and end together are not
    waited for once per run (elapsed / done x runs left overstates the last wave by up to `workers` x)."""
    if not done:
        return None
    wave_s = elapsed / math.ceil(done / workers)
    return max(0.0, wave_s * math.ceil(total / workers) - elapsed)


def eta_text(elapsed: float, done: int, total: int, workers: int) -> str:
    """'elapsed E min, ETA T min' (ETA '?' before the first run finishes)."""
    eta = eta_s(elapsed, done, total, workers)
    return f"elapsed {elapsed / 60:.1f} min, ETA {'?' if eta is None else f'{eta / 60:.1f} min'}"
