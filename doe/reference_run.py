"""The budget's reference run (postproc.budget), timed on this machine now: `./study reference-run`, the
first step of ./run_all.sh for a profile with a budget."""
import time
from typing import Any, Mapping

from core import layout, names
from core.jsonio import read_json
from core.params import child_input
from core.study import Study
from doe.keeper import current_invocation, merge_logs
from postproc.budget import EVENT, RIG, SEED, SHAPE
from runs import folder
from runs.launch import RunFailed, run_one
from runs.watch import Limits


def run(study: Study, budget: Mapping[str, Any]) -> float:
    """Run the reference run into results/<profile>/reference_run/ and return its cpu_s [s]; logged under the
    invocation running now in the wall log and in the kept runs' copy of it (doe.keeper), so that it travels
    with them. RunFailed if it did not finish."""
    out = study.paths.root / layout.REFERENCE_RUN
    doc = child_input(study.config, RIG, {"profile": budget["reference_profile"], "shape": SHAPE, "seed": SEED},
                      out.name)
    rc = run_one(doc, out, Limits.of(study.config), root=study.paths.root)
    if rc != 0 or folder.problem(out):
        raise RunFailed(f"the reference run failed (exit {rc}); log: {out / names.LOG}")
    cpu_s = float(read_json(out / names.RESULT)["cpu_s"])
    wall_log, invocation = study.paths.wall_log, current_invocation(study.paths.wall_log)
    if invocation:
        with open(wall_log, "a") as f:
            f.write(f"{invocation} {int(time.time())} {EVENT} cpu_s={cpu_s:.1f}\n")
        kept = layout.kept_wall_log(study.config, study.profile)
        if kept is not None and kept.parent.is_dir():
            merge_logs(wall_log, kept)
    return cpu_s
