"""params.json of a run, written by the parent before YADE starts: every value the
YADE child reads (it never reads config/study.toml)."""
from core.config import data_path, scale_notes
from core.names import SCALED_RIGS
from core.params import NOT_COMPARED, physics_hash, resolve, setup
from postproc import mse


def lab_context(cfg, rig, params):
    """What a run's own measurement compares with (not physics: left out of the physics hash)."""
    lab = cfg["lab"]
    if rig == "bucket":
        x_lab, h_lab = mse.lab_profile(data_path(cfg, lab["bucket_profile_csv"]))
        _, h_ref = mse.profile_for_rig(x_lab, h_lab, cfg["rigs"]["bucket"]["length_mm"], params["length_mm"],
                                       params["cell_mm"])
        return {"bucket_reference_h_mm": h_ref.tolist()}
    if rig == "anchor":
        return {"anchor_aor_deg": lab["anchor_aor_deg"]}
    if rig == "auger":
        return {"bulk_density_kg_m3": cfg["kernel"]["bulk_density_kg_m3"][0]}
    return {}


def child_input(cfg, rig, explicit, run_id):
    """params.json content of run `run_id` (without its token): raises ConfigError naming the bad
    key before anything is written."""
    params = resolve(cfg, rig, explicit)
    physics = setup(cfg, rig, params)
    return {"rig": rig, "run_id": run_id, "params": params,
            "explicit": {k: v for k, v in explicit.items() if k not in NOT_COMPARED},
            "setup": physics, "lab": lab_context(cfg, rig, params), "timeout_s": cfg["runner"]["run_timeout_s"],
            "scale": scale_notes(cfg, rig, params["profile"]) if rig in SCALED_RIGS else {},
            "config_hash": cfg["_hash"], "physics_hash": physics_hash(params, physics)}
