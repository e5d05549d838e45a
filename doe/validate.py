"""`./study validate`, the runs: verification at the optimum (bucket, anchor; at the design seed
and, with [doe] replicates = R, R - 1 more seeds) and the auger at the config's speeds ([lab].mass_flow_kg_s keys), into results/<profile>/validation/<name>/
(skipped when finished with the same physics), `jobs` at a time; postproc.validation summarises them.
"""
from pathlib import Path

from core import config, layout
from core.names import TESTS
from core.params import child_input, steel_from_acrylic
from doe.density import profile_density
from postproc.validation import speeds
from runs.launch import run_many
from runs.watch import Limits


def run_specs(cfg, profile, optimum, shape, seed, root):
    """{run name: (rig, explicit parameters)} of the validation runs."""
    rho = profile_density(cfg, profile, shape, root)
    base = {"profile": profile, "shape": int(shape), "seed": int(seed), **optimum,
            **({} if rho is None else {"density_kg_m3": rho})}
    specs = {}
    for test in TESTS:                       # verify_<test> at the design seed, then the replicates' seeds
        specs[f"verify_{test}"] = (test, base)
        for k in range(1, config.replicates(cfg, profile)):
            specs[f"verify_{test}_seed{seed + k}"] = (test, {**base, "seed": int(seed + k)})
    steel = steel_from_acrylic(cfg, optimum["ca_stat"], optimum["ca_roll"])
    for rpm in speeds(cfg):
        specs[f"auger_{rpm}"] = ("auger", {**base, **steel, "rpm": float(rpm)})
    return specs


def run_all(cfg, root, specs, jobs=1, log=print):
    """Run the validation runs not yet finished, `jobs` at a time, the augers (the longest) first;
    returns {name: exit code}."""
    docs = {name: child_input(cfg, rig, explicit, name) for name, (rig, explicit) in specs.items()}
    order = sorted(docs, key=lambda n: docs[n]["rig"] != "auger")
    return run_many({n: docs[n] for n in order}, Path(root) / layout.VALIDATION, Limits.of(cfg),
                    root, jobs, "validate", log)
