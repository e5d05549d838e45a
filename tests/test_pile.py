"""Pile rig (Table 4) at smoke scale: the auger records its outlet stream; the pile rig replays a
stream at its mass flow, a heap forms and its angle rises with corn-corn friction; resuming from a
checkpoint and freezing the pile's core keep the angle within the seed-to-seed sd.

The replay runs use a synthetic stream the test writes (1-sphere kernels falling from a lattice at
0.3 kg/s) so that each YADE run takes seconds; high friction (cc 0.5 / 0.1 rolling, plate 0.5 and
restitution 0.2) makes a 0.2 kg heap of 1-sphere kernels."""
import json
import os
import shutil
import signal
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, run_rig, study
from test_result_schema import GOOD, RUN
from core import config, params as P, reference
from physics import stream
from measure import angles

CFG = config.load()
RATE = 0.3                   # [kg/s] of the synthetic stream
HIGH = ("cc_stat=0.5", "cc_roll=0.1", "cp_stat=0.5", "cp_rest=0.2", "sample_hz=20", "steady_window_s=0.2")
AT = "0.2"                   # [kg] the pile compared between runs
GOOD_PILE = {**GOOD["pile"], **RUN}


def synthetic_stream(path, rate_kg_s, shape=1, duration=0.2, tick=0.02, height=0.1, speed=0.3, seed=0, twins=False,
                     rpm=None):
    """Write a stream record of kernels of `shape` leaving a square lattice `height` [m] above the plate
    (z = 0: the record's auger had its plate where the pile rig puts it) downwards at `speed` [m/s], one layer
    per `tick` [s], at `rate_kg_s`; returns its rate. With
    `twins`, a layer every second tick, each kernel beside a twin that overlaps it by 3/4 of its largest
    radius (a dense stream: every twin must wait a tick for room). `rpm`: the speed of the auger it stands for."""
    p = P.resolve(CFG, "pile", {"profile": "smoke", "shape": shape, "stream_file": str(path)})
    tpl = np.array(CFG["clumps"][str(shape)]["spheres_mm"]) * 1e-3
    mass = (4 / 3 * np.pi * tpl[:, 3] ** 3).sum() * p["density_kg_m3"]
    per_tick = int(round(rate_kg_s * tick / mass))
    side = int(np.ceil(np.sqrt(per_tick)))
    pitch = 2 * (np.abs(tpl[:, :3]).max() + tpl[:, 3].max()) + 1e-3
    lattice = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:per_tick] * pitch
    rng = np.random.default_rng(seed)
    t, members = [], []
    shifts = ([0.0, 0.0, 0.0], [2 * tpl[:, 3].max() - 0.75 * tpl[:, 3].max(), 0.0, 0.0]) if twins else ([0.0, 0.0, 0.0],)
    for k in range(0, int(round(duration / tick)), len(shifts)):
        for (x, y), shift in ((site, shift) for site in lattice for shift in shifts):
            t.append(k * tick)
            members.append(np.array([x, y, height]) + shift + rng.uniform(-2e-4, 2e-4, 3) + tpl[:, :3])
    n = len(t)
    stream.save(path, t, members, np.tile([0.0, 0.0, -speed], (n, 1)), np.zeros((n, 3)), np.tile([1.0, 0, 0, 0], (n, 1)),
                tpl, shape, mass, duration, 0.0, rate_kg_s,
                {"density_kg_m3": p["density_kg_m3"], "length_mm": 0.0, "plate_drop_mm": p["plate_drop_mm"],
                 **({} if rpm is None else {"rpm": rpm})})
    return n * mass / duration


# ---------------------------------------------------------------- numpy: the replay rule and the angle
def test_each_pass_is_the_record_turned_and_jittered_never_a_copy(tmp_path):
    synthetic_stream(tmp_path / "s.npz", RATE)
    rec = stream.load(tmp_path / "s.npz")
    a, b = stream.replay_pass(rec, 0, 1, 10.0, 5e-4), stream.replay_pass(rec, 1, 1, 10.0, 5e-4)
    assert b["t_s"] == pytest.approx(a["t_s"] + rec["duration_s"])              # the record cycled
    assert np.linalg.norm(a["members"] - b["members"], axis=2).min() > 0            # no kernel stacked on its twin
    assert a["turn_rad"] != b["turn_rad"] and abs(a["turn_rad"]) <= np.radians(10.0)
    shift = np.linalg.norm(a["members"] - rec["members"], axis=2)
    assert shift.max() <= 0.5 * 0.1 * np.radians(10.0) + 5e-4 + 1e-9 and shift.min() > 0   # turned within its range
    assert np.linalg.norm(a["vel"], axis=1) == pytest.approx(np.linalg.norm(rec["vel"], axis=1))   # speeds kept
    again = stream.replay_pass(rec, 1, 1, 10.0, 5e-4)
    assert np.array_equal(again["members"], b["members"])                           # (seed, pass) fixes it: resumable
    assert stream.rate(rec) == pytest.approx(RATE, rel=0.05)


def test_free_flight_and_overlap():
    m, v = stream.ballistic(np.array([[0.0, 0, 0], [0.01, 0, 0]]), [0.004, 0.004], np.array([1.0, 0, 0]),
                            np.array([0, 0, 10.0]), 0.1, 9.81)
    assert m.mean(axis=0) == pytest.approx([0.005 + 0.1, 0.0, -0.5 * 9.81 * 0.01])        # centre of mass: a parabola
    assert m[1] - m[0] == pytest.approx([0.01 * np.cos(1.0), 0.01 * np.sin(1.0), 0.0])     # turned by 10 rad/s x 0.1 s
    assert v == pytest.approx([1.0, 0, -0.981])
    r = np.array([0.004])
    assert stream.overlapping(np.zeros((1, 3)), r, np.array([[0.0079, 0, 0]]), r)
    assert not stream.overlapping(np.zeros((1, 3)), r, np.array([[0.0079 + 1e-4, 0, 0]]), r)   # within the 2 % slack


def test_a_stream_of_other_kernels_is_named(tmp_path):
    synthetic_stream(tmp_path / "s.npz", RATE)
    rec = stream.load(tmp_path / "s.npz")
    two = np.array(CFG["clumps"]["2"]["spheres_mm"]) * 1e-3
    assert [k for k, *_ in stream.mismatch(rec, two, 1100.0)] == ["template", "density_kg_m3"]
    with pytest.raises(ValueError, match="not a stream record"):
        np.savez(tmp_path / "x.npz", t_s=[0.0])
        stream.load(tmp_path / "x.npz")


def cone(angle_deg, radius, d=0.008, seed=0):
    """Sphere centres and radii filling a cone of `angle_deg` and base `radius` [m] on z = 0 (loose lattice)."""
    rng = np.random.default_rng(seed)
    g = np.arange(-radius, radius + d, d)
    x, y, z = (a.ravel() for a in np.meshgrid(g, g, np.arange(d / 2, radius, d)))
    keep = z + d / 2 <= (radius - np.hypot(x, y)) * np.tan(np.radians(angle_deg))
    c = np.column_stack([x, y, z])[keep] + rng.uniform(-1e-4, 1e-4, (keep.sum(), 3))
    return c, np.full(len(c), d / 2)


def test_silhouette_angle_reads_a_cone_and_a_layer_is_no_heap():
    c, r = cone(25.0, 0.15)
    fit = angles.pile_silhouette(c + [0.3, -0.1, 0.0], r, kernel_len=0.0126)
    assert fit["mean_deg"] == pytest.approx(25.0, abs=2.0) and fit["heap"]
    assert fit["apex_xy"] == pytest.approx([0.3, -0.1], abs=0.01)
    layer = angles.pile_silhouette(*cone(8.0, 0.25), kernel_len=0.0126)   # 35 mm high, 0.25 m across: spread
    assert not layer["heap"] and min(layer["drop_kernels"]) < 2.0


# ---------------------------------------------------------------- YADE: record and replay
def test_auger_records_its_steady_outlet_stream(tmp_path):
    """keep_pile = "stream": the kernels recorded below the record plane (record_drop_mm under the outlet)
    over >= record_s of steady flow carry the auger's mass flow."""
    r = run_rig(tmp_path / "a", "auger", "rpm=450", "keep_pile=stream", "time_cap_s=3.0", shape=1)
    rec = stream.load(tmp_path / "a" / r["stream_file"])
    assert r["stream_steady"] and rec["duration_s"] >= 0.5 and r["stream_kernels"] == len(rec["t_s"]) > 100
    assert stream.rate(rec) == pytest.approx(r["mass_flow_kg_s"], rel=0.03)
    assert rec["auger_flow_kg_s"] == r["mass_flow_kg_s"] and rec["shape"] == 1
    assert 0 < rec["t_s"].min() and rec["t_s"].max() <= rec["duration_s"] + 1e-9
    length, radius = rec["params"]["length_mm"] * 1e-3, rec["params"]["tube_inner_diameter_mm"] * 0.5e-3
    centre = rec["members"].mean(axis=1)
    assert np.all(centre[:, 0] > length) and np.all(centre[:, 2] < -radius - rec["params"]["record_drop_mm"] * 1e-3)
    assert np.linalg.norm(rec["ori"], axis=1) == pytest.approx(1.0)


SEEDS = range(1, 7)          # six seeds per arm: a mean of six differs from another's by more than one seed sd by
                             # chance alone in 8 % of machines' realisations (z = sqrt(6 / 2)); three gave 22 %


@pytest.fixture(scope="module")
def pours(tmp_path_factory):
    """The replay runs, two at a time: seeds 1-6 at high friction (seed 1 poured on to 0.3 kg), low corn-corn
    friction, seeds 1-6 with the frozen core, then seeds 1-6 resumed from their 0.1 kg checkpoints."""
    base = tmp_path_factory.mktemp("pile")
    path = base / "stream.npz"
    synthetic_stream(path, RATE)
    common = (f"stream_file={path}", *HIGH)
    masses = lambda seed: "pile_masses_kg=[0.1, 0.2, 0.3]" if seed == 1 else "pile_masses_kg=[0.1, 0.2]"
    freeze = ("freeze=1", "freeze_depth_kernels=3")
    first = {**{f"s{k}": (f"seed={k}", masses(k)) for k in SEEDS},
             "low": ("cc_stat=0.1", masses(2)),
             **{f"frozen{k}": (*freeze, f"seed={k}", masses(k)) for k in SEEDS}}
    with ThreadPoolExecutor(2) as pool:
        runs = dict(zip(first, pool.map(lambda n: run_rig(base / n, "pile", *common, *first[n], shape=1), first)))
        for k in SEEDS:                                           # a run folder killed after its 0.1 kg checkpoint
            src, dst = base / f"s{k}", base / f"resumed{k}"
            shutil.copytree(src, dst)
            shutil.copyfile(src / runs[f"s{k}"]["piles"]["0.1"]["checkpoint"], dst / "checkpoint.npz")
            (dst / "result.json").unlink()
        resumed = [f"resumed{k}" for k in SEEDS]
        runs.update(zip(resumed, pool.map(lambda k: run_rig(base / f"resumed{k}", "pile", *common, *first[f"s{k}"],
                                                            shape=1), SEEDS)))
    runs["seed_sd_deg"] = float(np.std([runs[f"s{k}"]["piles"][AT]["aor_deg"] for k in SEEDS], ddof=1))
    runs["base"] = base
    print({k: (v["piles"][AT]["aor_deg"], v["cpu_s"]) for k, v in runs.items() if isinstance(v, dict)},
          "seed sd", runs["seed_sd_deg"])
    return runs


def mean_angle(pours, arm):
    """Mean silhouette angle at AT [deg] of an arm's seeds ("s", "resumed", "frozen")."""
    return float(np.mean([pours[f"{arm}{k}"]["piles"][AT]["aor_deg"] for k in SEEDS]))


def test_replay_pours_at_the_recorded_mass_flow(pours):
    r = pours["s1"]
    assert r["fit_method"] == "steady" and r["flow_ratio"] == pytest.approx(1.0, abs=0.05)
    assert r["stream_flow_kg_s"] == pytest.approx(RATE, rel=0.05) and r["passes"] > 5 and r["kernels_dropped"] == 0
    t, m = np.array(r["mass_series"]).T
    assert np.all(np.diff(m) >= -1e-12) and r["on_plate_kg"] <= r["inserted_kg"]
    assert r["pile_masses_not_reached_kg"] == [] and r["measured"] == "as poured"
    assert set(r["piles"]) == {"0.1", "0.2", "0.3"}                                     # one pour, every mass
    cpu = [r["piles"][m]["cpu_s_total"] for m in ("0.1", "0.2", "0.3")]                 # what each mass cost
    assert 0 < cpu[0] < cpu[1] < cpu[2] <= r["cpu_s_total"]
    split = r["time_split"]                                    # where the time went: YADE's engines, the rig's Python
    parts = sum(split["engines_wall_s"].values()) + sum(split["python_wall_s"].values())
    assert {"collider", "contacts", "newton"} <= set(split["engines_wall_s"])
    assert split["engines_wall_s"]["contacts"] > 0
    assert set(split["python_wall_s"]) == {"insert", "count", "freeze", "piles"}
    assert 0.5 * split["wall_s"] < parts <= split["wall_s"] <= r["wall_s"]
    assert pours["frozen1"]["time_split"]["python_wall_s"]["freeze"] > 0 == split["python_wall_s"]["freeze"]
    assert r["time_split_total_s"]["contacts"] == pytest.approx(split["engines_wall_s"]["contacts"])   # one process


def test_a_heap_forms_and_its_angle_rises_with_corn_corn_friction(pours):
    high = [pours[f"s{k}"]["piles"][AT] for k in SEEDS]
    low = pours["low"]["piles"][AT]
    assert all(p["heap"] for p in high) and all(p["mass_kg"] > 0.15 for p in high)
    mean_high = np.mean([p["aor_deg"] for p in high])
    assert mean_high - low["aor_deg"] > max(5.0, 3 * pours["seed_sd_deg"])
    assert 0.0 < pours["seed_sd_deg"]


def test_a_run_resumed_from_its_checkpoint_keeps_the_angle(pours):
    """A resume restarts every contact's tangential spring, which changes the run's chaotic history from there
    on as another seed would: the seeds' means are compared, within one seed sd (as for the frozen core)."""
    a, b = pours["s1"], pours["resumed1"]
    assert b["resumed_from_s"] == pytest.approx(a["piles"]["0.1"]["t_s"])
    assert "0.1" in b["piles"] and b["piles"]["0.1"] == a["piles"]["0.1"]             # carried, not re-measured
    assert abs(mean_angle(pours, "resumed") - mean_angle(pours, "s")) <= pours["seed_sd_deg"]
    assert b["inserted_kg"] == pytest.approx(a["inserted_kg"], rel=0.02)
    total, own = b["time_split_total_s"], b["time_split"]["engines_wall_s"]          # the pour's split, resumes in
    assert total["contacts"] > own["contacts"] > 0 and total["python insert"] > b["time_split"]["python_wall_s"]["insert"]
    size = (pours["base"] / "s1" / "checkpoint.npz").stat().st_size
    assert size < 200 * b["n_clumps"] + 10_000                                        # compact: < 200 bytes a kernel


def test_a_frozen_core_keeps_the_angle(pours):
    """Freezing changes each run's chaotic history as another seed would (two single runs differ by sqrt(2)
    seed sd on average), so the seeds' means are compared: within one seed sd."""
    frozen = [pours[f"frozen{k}"] for k in SEEDS]
    assert all(f["n_frozen_max"] > 0 for f in frozen) and frozen[0]["piles"]["0.3"]["n_frozen"] > 0
    same = lambda pile: {k: v for k, v in pile.items() if k != "cpu_s_total"}          # a process's CPU time aside
    assert same(frozen[0]["piles"]["0.1"]) == same(pours["s1"]["piles"]["0.1"])     # nothing frozen yet: the same run
    assert abs(mean_angle(pours, "frozen") - mean_angle(pours, "s")) <= pours["seed_sd_deg"]


def test_a_dense_stream_waits_where_it_was_due_and_nothing_is_inserted_below_the_plate(tmp_path):
    """Every twin of the dense stream overlaps its kernel: it waits, held where it was due, and finds room at the
    next insertion (its kernel has fallen on). Carried on in free flight beside its kernel instead, it would overlap
    it all the way down, then the pile, and be inserted below the plate and lost (the fault of the first full-size
    replays, 15 % of their mass; this stream lost 1.8 of 2.2 kg inserted that way, flow ratio 0.13)."""
    synthetic_stream(tmp_path / "s.npz", RATE, twins=True, speed=0.6)
    lumpy = [h for h in HIGH if not h.startswith("steady_window_s")] + ["steady_window_s=0.4"]   # a layer per 40 ms
    r = run_rig(tmp_path / "d", "pile", f"stream_file={tmp_path / 's.npz'}", *lumpy, "pile_masses_kg=[0.3]", shape=1)
    assert r["kernels_waited"] > 100 and r["kernels_dropped"] == 0 and r["lost_kg"] == 0.0
    assert r["fit_method"] == "steady" and r["flow_ratio"] == pytest.approx(1.0, abs=0.05)


def test_a_signal_asks_a_running_pour_for_a_checkpoint(tmp_path):
    """kill -USR1 <pid> (e.g. before a session ends): the pour writes checkpoint.npz at its next insertion,
    says so in its log, and goes on to its last mass."""
    synthetic_stream(tmp_path / "s.npz", RATE)
    out = tmp_path / "p"
    sets = [a for s in (f"stream_file={tmp_path / 's.npz'}", *HIGH, "pile_masses_kg=[0.05, 0.3]") for a in ("--set", s)]
    proc = subprocess.Popen([ROOT / "study", "run-one", "pile", "--profile", "smoke", "--shape", "1", "--out", out, *sets],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 600
    while not (out / "pile_0.05.vtk").exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.1)
    yade = [int(d.name) for d in Path("/proc").iterdir() if d.name.isdigit() and _cwd(d) == out
            and b"pile.py" in (d / "cmdline").read_bytes()]
    assert len(yade) == 1, "the pour ended before the signal could be sent"
    os.kill(yade[0], signal.SIGUSR1)
    assert proc.wait(timeout=600) == 0
    log = (out / "log.txt").read_text()
    assert log.count("(asked by a signal)") == 1, log[-2000:]
    assert set(json.loads((out / "result.json").read_text())["piles"]) == {"0.05", "0.3"}


def _cwd(proc_dir):
    try:
        return (proc_dir / "cwd").resolve()
    except OSError:
        return None


def test_a_pile_needs_a_stream_of_its_kernels(tmp_path):
    p = study("run-one", "pile", "--profile", "smoke", "--out", tmp_path / "n")
    assert p.returncode == 2 and "stream_file" in p.stderr and not (tmp_path / "n" / "params.json").exists()
    synthetic_stream(tmp_path / "s.npz", RATE, shape=1)
    p = study("run-one", "pile", "--profile", "smoke", "--shape", "2", "--set", f"stream_file={tmp_path / 's.npz'}",
              "--out", tmp_path / "m")
    assert p.returncode == 2 and "template" in p.stderr
    p = study("run-one", "pile", "--profile", "smoke", "--shape", "1", "--set", f"stream_file={tmp_path / 's.npz'}",
              "--set", "plate_drop_mm=200", "--out", tmp_path / "p")                   # the stream 250 mm under the outlet
    assert p.returncode == 2 and "plate_drop_mm = 200.0" in p.stdout + p.stderr and "the plate must lie below" in p.stdout + p.stderr
    p = study("run-one", "auger", "--profile", "smoke", "--set", "keep_pile=stream", "--set", "record_drop_mm=60",
              "--out", tmp_path / "r")
    assert p.returncode == 2 and "record_drop_mm" in p.stderr and "plate_drop_mm = 60.0" in p.stderr
    assert not (tmp_path / "r" / "params.json").exists()


def test_table4_layout_of_pile_runs(tmp_path):
    """Runs under a folder laid out as Table 4: ours = the mean over seeds, its sd, errors against the lab; an
    unfinished run kept with its checkpoint counts with the piles it measured so far, its stream found beside it
    by folder and name (made on another machine), and each cell gives the CPU time to its mass."""
    from core.jsonio import write_json
    from postproc import table4
    lab, paper = CFG["lab"]["pile_aor_deg"]["250"], CFG["paper_dem"]["pile_aor_deg"]["250"]
    for seed, angle in ((1, 22.0), (2, 24.0)):
        params = P.resolve(CFG, "pile", {"profile": "paper", "seed": seed, "stream_file": "s.npz"})
        piles = {"10": {"aor_deg": angle, "heap": True}, "20": {"aor_deg": angle + 1, "heap": seed == 1}}
        (tmp_path / f"r{seed}").mkdir()
        write_json(tmp_path / f"r{seed}" / "params.json", {"rig": "pile", "params": params})
        write_json(tmp_path / f"r{seed}" / "result.json", {**GOOD_PILE, "stream_rpm": 250.0, "piles": {
            m: {**GOOD_PILE["piles"]["0.1"], **v} for m, v in piles.items()}})
        reference.record(tmp_path / f"r{seed}", P.material_hash(CFG))
    rows = table4.layout_rows(CFG, table4.pile_runs(CFG, tmp_path))
    ten, twenty = rows[0], rows[1]
    assert (ten["rpm"], ten["mass_kg"], ten["lab_deg"], ten["paper_dem_deg"]) == ("250", 10.0, lab[0], paper[0])
    assert ten["ours_deg"] == 23.0 and ten["seed_sd_deg"] == pytest.approx(np.sqrt(2)) and ten["n_runs"] == 2
    assert ten["cpu_h"] is None                                               # records made before cpu_s_total
    (tmp_path / "stream_250_t2").mkdir()
    synthetic_stream(tmp_path / "stream_250_t2" / "stream.npz", RATE, rpm=250.0)
    run = tmp_path / "r3"                                                     # unfinished: 10 kg measured so far
    params = P.resolve(CFG, "pile", {"profile": "paper", "seed": 3, "stream_file": "/elsewhere/stream_250_t2/stream.npz"})
    run.mkdir()
    write_json(run / "params.json", {"rig": "pile", "params": params})
    book = {"piles": {"10": {**GOOD_PILE["piles"]["0.1"], "aor_deg": 26.0, "heap": True, "cpu_s_total": 7200.0}}}
    np.savez_compressed(run / "checkpoint.npz", book=json.dumps(book))
    reference.record(run, P.material_hash(CFG))
    runs = table4.pile_runs(CFG, tmp_path)
    assert [r.get("unfinished", False) for _, r in runs] == [False, False, True]
    ten3, twenty3 = table4.layout_rows(CFG, runs)[:2]
    assert ten3["ours_deg"] == 24.0 and ten3["n_runs"] == 3 and ten3["cpu_h"] == pytest.approx(2.0)
    assert twenty3 == twenty
    assert ten["rel_err_pct"] == pytest.approx(100 * (23.0 - lab[0]) / lab[0]) and ten["heap"]
    assert twenty["ours_deg"] == 24.0 and not twenty["heap"]
    assert rows[2]["ours_deg"] is None and rows[2]["n_runs"] == 0                       # 30 kg: not poured yet
    assert {r["rpm"] for r in rows} == {"250", "450"} and len(rows) == 8


def test_table4_figure_reads_each_kept_pile_as_the_camera_sees_it(tmp_path):
    """postproc.table4.silhouettes: the piles a kept checkpoint measured at Table 4's masses, from their compact
    snapshots: cones of spheres at 24 deg read 24 deg on each side; a mass Table 4 lacks is left out; the
    figure draws them."""
    from core.jsonio import write_json
    from postproc import figures, table4
    (tmp_path / "stream_450_t2").mkdir()
    synthetic_stream(tmp_path / "stream_450_t2" / "stream.npz", RATE, rpm=450.0)
    run = tmp_path / "pile_450_t2_seed1"
    run.mkdir()
    params = P.resolve(CFG, "pile", {"profile": "paper", "seed": 1, "stream_file": "/elsewhere/stream_450_t2/stream.npz"})
    write_json(run / "params.json", {"rig": "pile", "params": params})
    rng = np.random.default_rng(5)
    for mass in ("3", "10"):
        c = rng.uniform([-0.3, -0.3, 0.004], [0.3, 0.3, 0.14], (120000, 3))
        c = c[c[:, 2] + 0.004 <= (0.3 - np.hypot(c[:, 0], c[:, 1])) * np.tan(np.radians(24.0))]
        np.savez(run / f"pile_{mass}.npz", centres=c, radii=np.full(len(c), 0.004))
    piles = {m: {**GOOD_PILE["piles"]["0.1"], "aor_deg": 24.0, "file": f"pile_{m}.vtk"} for m in ("3", "10")}
    np.savez_compressed(run / "checkpoint.npz", book=json.dumps({"piles": piles}))
    reference.record(run, P.material_hash(CFG))
    [pile] = table4.silhouettes(CFG, tmp_path)
    assert (pile["rpm"], pile["mass_kg"], pile["seed"], pile["lab_deg"]) == ("450", 10.0, 1, CFG["lab"]["pile_aor_deg"]["450"][0])
    assert [f["angle_deg"] for f in pile["sides"]] == pytest.approx([24.0] * 4, abs=1.5)
    assert figures.table4_piles([pile], tmp_path / "fig.png").stat().st_size > 10_000


def test_replay_and_auger_piles_compared_ring_by_ring(tmp_path):
    """analyses.pile_ab: piles of the same cone (25 deg, each seed +- 0.5 deg) agree on every ring within 2 pooled
    sd; a replay whose cones are 7 deg flatter is said not to be faithful."""
    from types import SimpleNamespace
    from core.jsonio import write_json
    from analyses import pile_ab
    from core.params import material_hash
    from core.reference import record

    rng = np.random.default_rng(3)

    def run(name, angle, flow):                     # spheres at random under the cone's surface: each pile its own
        (tmp_path / name).mkdir()
        c = rng.uniform([-0.15, -0.15, 0.004], [0.15, 0.15, 0.1], (60000, 3))
        c = c[c[:, 2] + 0.004 <= (0.15 - np.hypot(c[:, 0], c[:, 1])) * np.tan(np.radians(angle))]
        np.savez(tmp_path / name / "pile_3.npz", centres=c, radii=np.full(len(c), 0.004))
        write_json(tmp_path / name / "result.json", {"mass_flow_kg_s": flow, "piles": {
            "3": {"file": "pile_3.vtk", "mass_kg": 3.0, "base_radius_m": 0.15}},
            "inserted_series": [[t, flow * t] for t in np.linspace(0.0, 2.0, 201)]})     # the replay's stream
        write_json(tmp_path / name / "params.json", {"params": {"sample_hz": 4.0, "steady_window_s": 0.5,
                                                                "steady_tol": 0.05}})
        record(tmp_path / name, material_hash(CFG))
    for seed, tilt in ((1, -0.5), (2, 0.5)):
        run(f"auger_seed{seed}", 25.0 + tilt, 1.97 + tilt / 50)
        run(f"replay_seed{seed}", 25.0 - tilt * 0.6, 1.96 + tilt / 50)
        run(f"flat_seed{seed}", 18.0 + tilt, 1.96 + tilt / 50)
    args = SimpleNamespace(replay=str(tmp_path / "replay_seed*"), auger=str(tmp_path / "auger_seed*"))
    text = pile_ab.report(CFG, args)
    assert "the replay is faithful" in text and "-0.010 kg/s (-0.5%) = -0.7 auger seed sd" in text
    args.replay = str(tmp_path / "flat_seed*")
    assert "the replay is NOT faithful" in pile_ab.report(CFG, args)
    args.auger = str(tmp_path / "auger_seed1")           # one auger run: the sd is the replays' alone (1 dof)
    assert "the replay is NOT faithful" in pile_ab.report(CFG, args)
    args.replay = str(tmp_path / "replay_seed*")
    text = pile_ab.report(CFG, args)
    assert "the replay is faithful" in text and "? auger seed sd (one auger run)" in text
    args.replay = str(tmp_path / "none*")
    assert pile_ab.report(CFG, args).startswith("not yet: 0 replay and 1 auger runs")


def test_a_committed_pile_run_keeps_its_piles_compact_and_its_checkpoint(pours, tmp_path):
    from doe import committed
    kept = committed.commit(CFG, pours["base"] / "s1", tmp_path, "./study run-one pile ...")
    assert {"pile_0.1.npz", "pile_0.2.npz", "pile_0.3.npz", "checkpoint.npz", "command.txt"} <= {f.name for f in kept.iterdir()}
    with np.load(kept / "pile_0.3.npz") as d:
        assert len(d["radii"]) == len(d["centres"]) == len(d["kernel"]) > 0
    assert (kept / "pile_0.3.npz").stat().st_size < (pours["base"] / "s1" / "pile_0.3.vtk").stat().st_size


def test_stream_overlap_scores_a_record_that_runs_into_itself(tmp_path):
    """analyses.stream_overlap: kernels recorded at rest, a layer per 20 ms at the same place, overlap the layer
    before (fallen 2 mm); kernels leaving at 0.6 m/s are 14 mm on, clear of the next layer."""
    from analyses import stream_overlap
    synthetic_stream(tmp_path / "slow.npz", RATE, speed=0.0)
    synthetic_stream(tmp_path / "free.npz", RATE, speed=0.6)
    slow, depth = stream_overlap.overlaps(stream.load(tmp_path / "slow.npz"))
    assert slow == pytest.approx(0.9) and depth > 0.5                  # every layer but the first
    assert stream_overlap.overlaps(stream.load(tmp_path / "free.npz")) == (0.0, 0.0)


def test_pile_cost_reads_the_cost_law_and_what_a_frozen_core_could_take(tmp_path):
    """analyses.pile_cost on two kept checkpoints of the same cone of kernels: at rest, every kernel deep enough
    may be frozen; spreading outward at 50 mm/s, none; a = CPU / m ** 2 and the whole pour's split read back."""
    from types import SimpleNamespace
    from core.jsonio import write_json
    from analyses import pile_cost
    p = P.resolve(CFG, "pile", {"profile": "paper", "shape": 2, "stream_file": "stream.npz"})
    grid = np.arange(-0.2, 0.2, 0.006)
    x, y, z = (a.ravel() for a in np.meshgrid(grid, grid, np.arange(0.0, 0.1, 0.006)))
    keep = z <= 0.1 * (1 - np.hypot(x, y) / 0.2)                             # a cone, 0.2 m base radius, 0.1 m high
    pos = np.stack([x[keep], y[keep], z[keep]], 1)
    outward = np.c_[pos[:, :2], np.zeros(len(pos))]
    outward *= 0.05 / np.maximum(np.linalg.norm(outward, axis=1), 1e-9)[:, None]
    for name, vel in (("pile_rest", np.zeros_like(pos)), ("pile_spreading", outward)):
        run = tmp_path / name
        run.mkdir()
        write_json(run / "params.json", {"params": p})
        book = {"on_plate_kg": 2.0, "cpu_before_s": 800.0, "split_before_s": {"contacts": 90.0, "newton": 10.0}}
        np.savez(run / "checkpoint.npz", pos=pos, vel=vel.astype(np.float32), landed=np.ones(len(pos), bool),
                 book=json.dumps(book))
    text = pile_cost.report(CFG, SimpleNamespace(runs=str(tmp_path / "pile_*")))
    assert "pile_rest: 2.00 kg, 800 CPU s" in text and "a = 200" in text
    assert "10 kg 5.6 core-h" in text and "40 kg 88.9 core-h" in text              # 200 * m ** 2 / 3600
    assert "contacts 90.0%, newton 10.0%" in text
    share = lambda run, what: float(text.split(f"{run}: ")[-1].split(f"{what}: ")[1].split("%")[0])
    deep = share("pile_rest", "kernel lengths")
    assert 10 < deep < 90 and share("pile_rest", "mm/s too") == deep                # at rest: all the deep ones
    assert share("pile_spreading", "kernel lengths") == deep and share("pile_spreading", "mm/s too") == 0.0
    assert "outward +50.0 mm/s" in text
