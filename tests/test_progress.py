"""The ETA of long work: right for serial runs, not doubled when parallel runs end together."""
import io

from runs.progress import eta_s
from runs.runners import Progress


def test_serial_runs_extrapolate_the_mean_run():
    assert eta_s(300.0, 3, 10, 1) == 700.0
    assert eta_s(0.0, 0, 10, 1) is None


def test_parallel_runs_that_end_together_leave_no_wave_to_wait_for():
    # two runs on two workers: the first ends at 88 min, the second is in the same wave
    assert eta_s(88 * 60.0, 1, 2, 2) == 0.0
    # 22 runs on 2 workers, waves of 100 s: 10 done at 500 s leave 6 waves of 100 s, not 12 runs' worth
    assert eta_s(500.0, 10, 22, 2) == 600.0


def test_progress_lines_count_failed_runs_out_of_the_eta():
    out = io.StringIO()
    bar = Progress(4, out, "run", workers=2)
    bar.show(0, 0)
    bar.t0 -= 100.0
    bar.show(2, 1)               # one wave of 100 s done, one run left of the 3 that can still finish
    lines = out.getvalue().splitlines()
    assert lines[0] == "[run] 0/4 done, 0 failed, elapsed 0.0 min, ETA ?"
    assert lines[1].startswith("[run] 2/4 done, 1 failed, elapsed 1.7 min, ETA 1.7 min")
