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


def test_the_study_line_costs_each_rig_by_its_own_runs_and_names_a_rig_not_timed_yet(tmp_path):
    """Two augers left after the set check: no bucket or anchor mean stands for them."""
    import json
    from core.study import Study
    from doe.study_progress import line, planned
    st = Study.open(None, tmp_path, "smoke")
    plan, _ = planned(st.config, "smoke")
    for rig in ("bucket", "anchor"):
        for k in range(plan[rig]):
            run = tmp_path / "smoke" / "calibrate" / "runs" / f"{rig}_s2_r00_{k:02d}"
            run.mkdir(parents=True)
            (run / "result.json").write_text(json.dumps({"cpu_s": 60.0}))
    text = line(st, 2)
    assert f"{2 * plan['bucket']} of {sum(plan.values())} runs done" in text
    assert "time left unknown until a run of each rig finishes (2 auger runs to run)" in text
    (tmp_path / "smoke" / "validation" / "auger_450").mkdir(parents=True)
    (tmp_path / "smoke" / "validation" / "auger_450" / "result.json").write_text(json.dumps({"cpu_s": 600.0}))
    assert "about 5 min left on 2 workers" in line(st, 2)                     # one auger of 600 s left
