"""HTML report and summary.json on small synthetic results folders (written in tmp_path only)."""
import copy
import html
import json
import re
from itertools import product

import meshio
import numpy as np
import pandas as pd
import pytest
from scipy.stats import beta

from postproc import table4
from postproc.html import fmt
from postproc.report import build_report
from postproc.report_data import ReportInputs, pile_curves
from core import config, jsonio

FACTORS = ("cc_stat", "cc_roll", "ca_stat", "ca_roll")


@pytest.fixture(scope="module")
def cfg():
    return config.load()


def make_results(root, cfg, validation=False):
    """A results folder like `./study analyze` leaves it: 3 design points x shapes 1, 2 x both tests,
    analysis files (shape 2 best) and, if asked, validation/ for 2 rpm x the profile's pile masses
    (piles and heaps are cones of 4 mm spheres). Returns the validation.json dict or None."""
    rng = np.random.default_rng(1)
    design = pd.DataFrame(rng.uniform(0.1, 0.5, (3, 4)).round(6), columns=FACTORS).assign(point=["p01", "p02", "p03"])
    runs = pd.DataFrame([{"run_id": f"{t}_s{s}_{d.point}", "test": t, "shape": s, "point": d.point,
                          **d[list(FACTORS)], "aor_deg": 20.0 + k, "cpu_h": 0.01 * s,
                          "fill_bulk_density_kg_m3": 500.0 + 10 * k + s, "profile": root.name}
                         for t, s, (k, d) in product(("bucket", "anchor"), (1, 2), design.iterrows())])
    for r in runs.itertuples():
        (root / "runs" / r.run_id).mkdir(parents=True)
        jsonio.write_json(root / "runs" / r.run_id / "params.json", {"config_hash": cfg["_hash"]})
        jsonio.write_json(root / "runs" / r.run_id / "result.json", {"versions": {"yade": "2023.02a"}})
    (root / "analysis").mkdir()
    design.to_csv(root / "design.csv", index=False)
    runs.to_csv(root / "runs.csv", index=False)
    runs.groupby(["test", "shape"])["cpu_h"].agg(runs="size", cpu_h_mean="mean", cpu_h_total="sum") \
        .reset_index().to_csv(root / "cost.csv", index=False)
    runs.assign(mse=100.0 + runs.index, mean_abs_error=5.0).to_csv(root / "analysis/mse.csv", index=False)
    pd.DataFrame([{"shape": s, **{f"{t}_p{p}": p / 10 + s for t in ("bucket", "anchor") for p in (10, 20, 50)},
                   "bucket_cpu_h_per_sim": 0.01 * s, "anchor_cpu_h_per_sim": 0.01 * s, "score": 3.0 - s,
                   "cpu_h_per_sim": 0.02 * s, "best": s == 2} for s in (1, 2)]).to_csv(root / "analysis/shapes.csv",
                                                                                       index=False)
    model = {"terms": ["cc_stat"], "coefficients": {"Intercept": 300.0, "cc_stat": 55.5},
             "pvalues": {"Intercept": 0.001, "cc_stat": 0.0321}, "r2": 0.8765, "rmse": 12.3, "cv_rmse": 20.1, "n": 3}
    jsonio.write_json(root / "analysis/metamodels.json", {str(s): {"bucket": {**model, "r2": 0.1 * s},
                                                                  "anchor": model} for s in (1, 2)})
    optimum = {"best_shape": 2, "optimum": dict(zip(FACTORS, (0.2, 0.01, 0.3, 0.05))),
               "method": "desirability on the meta-models", "predicted_mse": {"mse_mm2": 90.0, "mse_deg2": 40.0},
               "desirability": 0.9, "n_random": 5000, "seed": 7}
    jsonio.write_json(root / "analysis/optimum.json", optimum)
    pd.concat([pd.DataFrame({**optimum["optimum"], f: [0.0, 0.2, 0.5], "pred_mse_mm2": [1.0, 2.0, 3.0],
                             "pred_mse_deg2": [3.0, 2.0, 1.0], "D": [0.5, 1.0, 0.5], "factor": f})
               for f in FACTORS]).to_csv(root / "analysis/profiles.csv", index=False)
    if not validation:
        return None

    def run(name, files=(), **result):
        """A run folder validation/<name> with result.json and cone point clouds named in files."""
        folder = root / "validation" / name
        folder.mkdir(parents=True)
        x, y, z = np.mgrid[-80:81:8, -80:81:8, 4:40:8].reshape(3, -1) * 1e-3
        keep = z < 0.04 * (1 - np.hypot(x, y) / 0.08)
        for f in files:
            meshio.write_points_cells(folder / f, np.c_[x, y, z][keep], [("vertex", np.arange(keep.sum())[:, None])],
                                      point_data={"radius": np.full(keep.sum(), 4e-3)})
        jsonio.write_json(folder / "result.json", {"cpu_s": 360.0, **result})
        return f"validation/{name}"

    masses = [str(float(m)) for m in config.rig_values(cfg, "auger", root.name)["pile_masses_kg"]]
    pd.DataFrame({"x_mm": [2.5, 7.5, 12.5], "h_sim_mm": [30.0, 20.0, 10.0], "h_lab_mm": [28.0, 19.0, 9.0]}) \
        .to_csv(root / run("verify_bucket", ["particles.vtk"]) / "profile.csv", index=False)
    lab, paper = cfg["lab"], cfg["paper_dem"]
    v = {"shape": 2, "optimum": optimum["optimum"], "ratio_450_250": {"ours": 1.61, "lab": 1.57, "paper_dem": 1.73},
         "verification": {
             "bucket": {"aor_deg": 22.2, "mse_mm2": 33.3, "lab_deg": 21.1, "lab_sd_deg": 1.5, "paper_dem_deg": 22.9,
                        "rel_err_pct": 5.21, "paper_rel_err_pct": 8.5, "run_dir": "validation/verify_bucket"},
             "anchor": {"aor_deg": 30.3, "aor_positions_deg": [29.0, 30.0, 31.0, 31.2], "mse_deg2": 4.4,
                        "lab_deg": 29.8, "lab_sd_deg": 3.5, "paper_dem_deg": 31.9, "rel_err_pct": 1.68,
                        "paper_rel_err_pct": 7.0, "run_dir": run("verify_anchor", ["particles.vtk"])}},
         "auger": {rpm: {"rpm": float(rpm), "mass_flow_kg_s": flow, "mass_flow_r2": 0.999,
                         "fit_window_s": [0.5, 1.5], "steady": rpm == "250", "t_end_s": 1.5, "cpu_s": 1800.0,
                         "steady_rule": "steady when the rate over the last 0.5 s ...", "full_size": True,
                         "liggghts_committed": {"mass_flow_kg_s": 1.9, "sd_kg_s": 0.01, "n": 2, "seeds": [1, 2],
                                                "source": "reference/crosscheck"} if rpm == "250" else None,
                         "lab_kg_s": lab["mass_flow_kg_s"][rpm],
                         "lab_sd_kg_s": lab["mass_flow_sd_kg_s"][rpm], "paper_dem_kg_s": paper["mass_flow_kg_s"][rpm],
                         "rel_err_pct": 100 * (flow / lab["mass_flow_kg_s"][rpm] - 1),
                         "capacity_estimate_kg_s": 2 * flow, "volumetric_efficiency": 0.5,
                         "pile_aor_deg": {m: 21.0 + k for k, m in enumerate(masses)},
                         "lab_pile_aor_deg": dict(zip(masses, lab["pile_aor_deg"][rpm])),
                         "paper_pile_aor_deg": dict(zip(masses, paper["pile_aor_deg"][rpm])),
                         "pile_rel_err_pct": {m: 1.5 + k for k, m in enumerate(masses)},
                         "piles": {m: {"measured": "as poured", "height_mm": 40.0, "n_kernels": 900, "mass_kg": 0.3}
                                   for m in masses},
                         "run_dir": run(f"auger_{rpm}", [f"pile_{m}.vtk" for m in masses],
                                        mass_series=[[t, flow * t] for t in np.arange(0.0, 2.01, 0.25)],
                                        mass_flow_kg_s=flow, fit_window_s=[0.5, 1.5],
                                        pile_snapshots={f"{float(m):.6g}": f"pile_{m}.vtk" for m in masses})}
                   for rpm, flow in (("250", 1.45), ("450", 2.33))}}
    jsonio.write_json(root / "validation/validation.json", v)
    return v


def tables(page):
    """{caption: [[cell text, ...] per row]} of every captioned table of a report page."""
    return {html.unescape(cap): [[html.unescape(c) for c in re.findall(r"<t[dh]>(.*?)</t[dh]>", row)]
                                 for row in re.findall(r"<tr>(.*?)</tr>", body, re.S)]
            for cap, body in re.findall(r"<table><caption>(.*?)</caption>(.*?)</table>", page, re.S)}


def table_starting(page, prefix):
    """Rows of the table whose caption starts with prefix."""
    return next(rows for cap, rows in tables(page).items() if cap.startswith(prefix))


def test_report_without_validation_builds_and_says_so(tmp_path, cfg):
    root = tmp_path / "smoke"
    make_results(root, cfg)
    cfg = copy.deepcopy(cfg)
    cfg["profiles"]["smoke"]["description"] = "tiny <script>alert(1)</script> rigs"
    page = build_report(cfg, root).read_text()
    summary = json.loads((root / "report/summary.json").read_text())
    assert "validation not run" in page and "REDUCED RUNS" in page
    assert "<script" not in page and "tiny &lt;script&gt;" in page
    for src in re.findall(r'<img src="([^"]+)"', page):
        assert (root / "report" / src).is_file()
    kept = bool(table4.silhouettes(cfg))                    # Table 4's figure, from the committed pile runs
    assert len(re.findall("<img ", page)) == 4 + kept and page.count("not drawn (validation not run)") == 4
    assert summary["verification"] == dict.fromkeys(f"{t}_{k}" for t in ("bucket", "anchor")
                                                    for k in ("aor_deg", "rel_err_pct", "mean_deg", "sd_deg", "n"))
    masses = [str(float(m)) for m in config.rig_values(cfg, "auger", "smoke")["pile_masses_kg"]]
    assert summary["validation"]["mass_flow_kg_s"] == {"250": None, "450": None}
    assert summary["validation"]["pile_aor_deg"]["450"] == dict.fromkeys(masses)
    assert summary["validation_run"] is False and summary["best_shape"] == 2
    assert summary["scale"]["bucket"] == config.scale_notes(cfg, "bucket", "smoke")
    assert summary["total_cpu_h"] == pytest.approx(pd.read_csv(root / "runs.csv")["cpu_h"].sum())
    assert {"profile", "config_hash", "optimum", "optimum_method", "metamodels", "versions"} <= set(summary)


def test_report_with_validation_matches_validation_json(tmp_path, cfg):
    root = tmp_path / "paper"
    v = make_results(root, cfg, validation=True)
    page = build_report(cfg, root).read_text()
    summary = json.loads((root / "report/summary.json").read_text())
    assert summary["verification"]["anchor_aor_deg"] == v["verification"]["anchor"]["aor_deg"]
    assert summary["verification"]["bucket_rel_err_pct"] == v["verification"]["bucket"]["rel_err_pct"]
    for rpm, a in v["auger"].items():
        assert summary["validation"]["mass_flow_kg_s"][rpm] == a["mass_flow_kg_s"]
        assert summary["validation"]["mass_flow_rel_err_pct"][rpm] == a["rel_err_pct"]
        assert summary["validation"]["pile_aor_deg"][rpm] == a["pile_aor_deg"]
        assert summary["validation"]["pile_rel_err_pct"][rpm] == a["pile_rel_err_pct"]
    assert summary["total_cpu_h"] == pytest.approx(pd.read_csv(root / "runs.csv")["cpu_h"].sum() + 4 * 0.1)
    kept = bool(table4.silhouettes(cfg))                    # Table 4's figure, from the committed pile runs
    assert len(summary["figures"]) == 8 + kept and all((root / "report" / f).is_file() for f in summary["figures"])
    t4 = table_starting(page, "Angle of repose")
    assert t4[0][:6] == ["Pile mass (kg)", "Auger speed (rpm)", "Test", "Paper DEM", "Ours", "rel. error (%)"]
    assert len(t4) == 1 + 8
    paper = cfg["paper_dem"]["pile_aor_deg"]
    assert [row[3] for row in t4[1:]] == [fmt(a) for rpm in ("250", "450") for a in paper[rpm]]
    flow = table_starting(page, "Steady-state mass flow")
    assert flow[0][4] == "Paper DEM (kg/s)" and flow[1][4] == fmt(cfg["paper_dem"]["mass_flow_kg_s"]["250"])
    assert [row[8:10] for row in flow[1:]] == [["0.50-1.50", "yes"], ["0.50-1.50", "NO (time cap)"]]
    assert [row[2] for row in flow[1:]] == [f"{fmt(1.9)} ± {fmt(0.01)} (2 seeds)", "none committed"]  # LIGGGHTS twins
    assert "Mass flow of the full-size auger" in page and "steady when the rate over the last 0.5 s" in page
    assert table_starting(page, "Verification")[0][3] == "Paper DEM (deg)"
    assert "validation not run" not in page
    curves = pile_curves(ReportInputs(cfg, root), v["auger"]["250"])      # snapshot keys '10' vs '10.0' in validation.json
    label = f"10 kg: ours 21.0°, lab {cfg['lab']['pile_aor_deg']['250'][0]}°"
    assert len(curves) == 4 and max(curves[label][1]) == pytest.approx(40.0, abs=4.0)   # cone height 40 mm


def test_numbers_in_the_html_are_those_of_the_analysis_files(tmp_path, cfg):
    root = tmp_path / "smoke"
    make_results(root, cfg)
    page = build_report(cfg, root).read_text()
    shapes = pd.read_csv(root / "analysis/shapes.csv")
    best = int(shapes.loc[shapes["best"], "shape"].iloc[0])
    model = jsonio.read_json(root / "analysis/metamodels.json")[str(best)]["bucket"]
    optimum = jsonio.read_json(root / "analysis/optimum.json")
    assert f"Best shape: {best} " in page
    fit = dict((row[0], row[1:]) for row in table_starting(page, "Bucket MSE meta-model: ours"))
    assert fit["R²"] == [fmt(model["r2"]), fmt(cfg["paper_dem"]["bucket_metamodel"]["r2"])]
    assert fit["Terms"][0] == ", ".join(model["terms"])
    opt = table_starting(page, "Calibrated friction coefficients")
    assert opt[0][2].startswith("Paper Table 2")
    assert [row[1] for row in opt[1:]] == [fmt(optimum["optimum"][f]) for f in FACTORS]
    assert optimum["method"] in page


def test_a_pile_of_a_mass_table_4_lacks_is_shown_and_not_compared(tmp_path, cfg):
    """The quick profile's 1 kg heap: in the Table-4 layout with no lab value, and a sentence says why."""
    root = tmp_path / "paper"
    v = make_results(root, cfg, validation=True)
    for a in v["auger"].values():
        a["pile_aor_deg"], a["pile_rel_err_pct"] = {"1": 22.5}, dict.fromkeys(a["lab_pile_aor_deg"])
        a["piles"] = {"1": {"measured": "at rest", "height_mm": 52.5, "n_kernels": 2800, "mass_kg": 0.98}}
    jsonio.write_json(root / "validation/validation.json", v)
    page = build_report(cfg, root).read_text()
    piles = table_starting(page, "Angle of repose (deg) of the pile")
    assert [row[:3] for row in piles[1:]] == [["1", "250", "n/a"], ["1", "450", "n/a"]]
    assert [row[4] for row in piles[1:]] == [fmt(22.5)] * 2
    assert [row[6:] for row in piles[1:]] == [["at rest", fmt(0.98), "2800", fmt(52.5)]] * 2   # how it was measured
    assert "Piles of 1 kg have no lab or paper value" in html.unescape(page)


def test_report_shows_the_crosscheck_and_the_auger_assumptions(tmp_path, cfg):
    from bench import crosscheck_runs as cr
    root = tmp_path / "paper"
    make_results(root, cfg, validation=True)
    docs = cr.docs(cfg, "paper", 2, [250.0], [1, 2], {})
    out = cr.compare(docs, {"250_seed1": {"mass_flow_kg_s": 1.1, "cpu_s": 3600.0},
                            "250_seed2": {"mass_flow_kg_s": 1.2, "cpu_s": 3600.0}},
                     {"250_seed1": {"mass_flow_kg_s": 1.4, "cpu_s": 360.0},
                      "250_seed2": {"mass_flow_kg_s": 1.5, "cpu_s": 360.0}})
    (root / "crosscheck").mkdir()
    jsonio.write_json(root / "crosscheck/crosscheck.json",
                      {"profile": "paper", "shape": 2, "seeds": [1, 2], "sets": [], "rpm": out})
    (root / "auger_assumptions").mkdir()
    pd.DataFrame([{"variant": "hopper_100", "what": "hopper head 100 mm", "rpm": 250, "mass_flow_kg_s": 1.0,
                   "r2": 0.99, "fit": "steady", "flow_rule_0.25s_kg_s": None, "flow_last_0.5s_kg_s": 1.1,
                   "lab_kg_s": 1.52, "rel_err_pct": -34.2, "cpu_h": 0.4}]
                 ).to_csv(root / "auger_assumptions/assumptions.csv", index=False)
    page = build_report(cfg, root).read_text()
    cross = table_starting(page, "Code-to-code check")
    assert cross[1][:4] == ["250", f"{fmt(1.15)} ± {fmt(np.std([1.1, 1.2], ddof=1))}",
                            f"{fmt(1.45)} ± {fmt(np.std([1.4, 1.5], ddof=1))}", fmt(100 * 0.3 / 1.15)]
    assert cross[1][4].startswith("differ") and cross[1][-2:] == [fmt(1.0), fmt(0.1)]
    assert "YADE's here its spin relative to the screw" in html.unescape(page)      # the config's wall_spin
    rows = table_starting(page, "./study auger-assumptions")
    assert rows[1][:3] == ["hopper_100", "hopper head 100 mm", "250"] and rows[1][9] == fmt(-34.2)
    assert rows[1][7] == fmt(1.1)


@pytest.mark.parametrize("paper_table2, readable", [(24.0, True), (31.4, False)])
def test_scale_bridge_says_whether_the_calibration_reads_at_paper_scale(tmp_path, cfg, paper_table2, readable):
    from postproc.rig_check import rig_check
    root = tmp_path / "quick"
    make_results(root, cfg)
    runs = pd.DataFrame([{"rig": "anchor", "point": pt, "seed": s, "aor_deg": a + d}
                         for pt, a in (("low", 20.0), ("table2", 24.0), ("high", 36.0)) for s, d in ((11, -1), (12, 1))])
    result, _ = rig_check(runs, {"anchor": {"table2": paper_table2}})
    (root / "rig_check").mkdir()
    jsonio.write_json(root / "rig_check/rig_check.json", {"profile": "quick", "shape": 2, "seeds": [11, 12], **result})
    page = html.unescape(build_report(cfg, root).read_text())
    bridge = table_starting(page, "Scale bridge")
    assert bridge[1][:5] == ["anchor", "table2", fmt(24.0), fmt(paper_table2), fmt(24.0 - paper_table2)]
    if readable:
        assert "can be read as a paper-scale one" in page
    else:
        assert "can NOT be read as a paper-scale one: the reduced anchor reads -7.4 deg" in page


def test_an_empty_calibrated_set_names_the_closest_sampled_set(tmp_path, cfg):
    from postproc.report_calibration import calibrated_section
    from postproc.report_headline import headline
    root = tmp_path / "smoke"
    make_results(root, cfg)
    empty = {"lo": float("nan"), "hi": float("nan"), "verdict": "empty: no parameter set matches both targets",
             "text": "no sampled parameter set matches the lab targets"}
    nearest = {**dict(zip(FACTORS, (0.1, 0.0, 0.12, 0.08))), "pred_bucket_aor_deg": 27.4, "z_bucket_aor_deg": 2.3,
               "pred_anchor_aor_deg": 31.0, "z_anchor_aor_deg": 0.2}
    cal = {"shape": 2, "calibrated_set": {f: empty for f in FACTORS}, "calibrated_set_size": 0,
           "calibrated_set_acceptance": 0.0, "calibrated_set_nearest": nearest,
           "noise": {"bucket_aor_deg": {"sd": 1.8, "n": 3}},
           "surrogates": {"bucket_aor_deg": {"discrepancy_sd": 0.9}, "anchor_aor_deg": {"discrepancy_sd": 5.0},
                          "bucket_mse_mm2": {"discrepancy_sd": 210.0}}}
    jsonio.write_json(root / "analysis/calibration.json", cal)
    study = ReportInputs(cfg, root)
    section = html.unescape(calibrated_section(study))
    assert "cross-validation shows). No parameter set matches both lab angles" in section and "OUTSIDE" not in section
    assert "cc_stat 0.1, cc_roll 0, ca_stat 0.12, ca_roll 0.08" in section
    assert "bucket angle (deg) 27.4 (z +2.3); anchor angle (deg) 31 (z +0.2)" in section
    top = html.unescape(headline(study, "", {"cpu_s": 1.0, "wall_s": None, "runs": 1}))
    assert "./study calibrate" in top
    assert "cross-validation): bucket angle (deg) 0.9, anchor angle (deg) 5." in top and "210" not in top
    cal.update(calibrated_set_size=5, calibrated_set_acceptance=0.01)      # a set: no such sentence
    jsonio.write_json(root / "analysis/calibration.json", cal)
    section = html.unescape(calibrated_section(ReportInputs(cfg, root)))
    assert "closest sampled set" not in section and "cross-validation shows). The desirability optimum lies" in section


def test_anchor_runs_whose_heap_never_stood_free_are_counted(tmp_path, cfg):
    root = tmp_path / "smoke"
    make_results(root, cfg)
    runs = pd.read_csv(root / "runs.csv")
    anchor = runs["test"] == "anchor"
    runs.loc[anchor, "lift_ended_by"] = "height"
    runs.loc[anchor, "heap_free_s"] = [2.5, None, 3.0, None, None, 1.0]     # 3 of 6 touched the bed to the end
    runs.to_csv(root / "runs.csv", index=False)
    page = build_report(cfg, root).read_text()
    assert "3 anchor runs ended their lift while the bed still touched the heap" in page


def test_report_shows_the_sequential_rounds_beside_the_lhs_and_the_cost(tmp_path, cfg):
    from core.layout import Paths
    from core.problem import CalibrationProblem
    from core.study import Study
    from doe import calibrate, cost
    from doe.design import sample
    root = tmp_path / "smoke"
    make_results(root, cfg)
    bounds = {f: tuple(b) for f, b in cfg["doe"]["bounds"].items()}

    def evaluate(points):      # angles rising with friction, the noise of a point fixed by its values
        x = points[list(FACTORS)].to_numpy()
        z = np.random.default_rng(np.round(x.sum(axis=1) * 1e6).astype(np.int64)).standard_normal((2, len(x)))
        return {"bucket_aor_deg": 12 + 25 * x[:, 0] + 80 * x[:, 1] + 15 * x[:, 2] + 1.5 * z[0],
                "anchor_aor_deg": 14 + 30 * x[:, 0] + 120 * x[:, 1] + 2 * x[:, 2] + 2.5 * z[1]}

    lhs_x = sample(bounds, 27, 3)[list(FACTORS)]
    sds = {"bucket_aor_deg": 1.5, "anchor_aor_deg": 2.5}
    (root / "calibrate").mkdir()
    records, versus, checked = calibrate.calibrate(Study(cfg, "smoke", Paths(root)), CalibrationProblem.of(cfg, sds), 2,
                                                   evaluate, n_init=8, q=2, budget=12, lhs=(lhs_x, evaluate(lhs_x)),
                                                   check=3, check_evaluate=evaluate)
    jsonio.write_json(root / "cost_estimate.json", {"paper_calibration": cost.paper_calibration(cfg)})
    page = html.unescape(build_report(cfg, root).read_text())
    rows = table_starting(page, "Calibrated set per round")
    assert [r[1] for r in rows[1:]] == [str(r["points"]) for r in records] + ["27"]
    assert rows[-1][0] == "LHS" and rows[-1][2] == fmt(100 * versus["lhs_set"]["acceptance"])
    n = versus["points_to_lhs_tightness"]
    assert (f"from {n} points on" if n else "not yet as tight") in page
    assert checked["checked"] == 3 and f"Set check: {checked['matched']} of 3 points drawn" in page
    paper = cost.paper_calibration(cfg)["estimated"]
    assert f"Latin hypercube of 27 points {fmt(paper['lhs_core_h'], '.3g')} core-h" in page
    assert (root / "report" / "fig11_calibrate_rounds.png").is_file()
    made = jsonio.read_json(root / "calibrate" / "calibrate.json")
    assert made["config_hash"] == cfg["_hash"] and "numpy" in made["versions"]
    summary = json.loads((root / "report" / "summary.json").read_text())
    k = checked["matched"]
    ci = [beta.ppf(0.025, k, 4 - k) if k else 0.0, beta.ppf(0.975, k + 1, 3 - k) if k < 3 else 1.0]  # Clopper-Pearson
    assert summary["sequential"] == {"points": records[-1]["points"], "runs": 2 * records[-1]["points"],
                                     "converged": records[-1]["converged"], "lhs_points": 27,
                                     "points_to_lhs_tightness": n,
                                     "set_check": {"checked": 3, "matched": k, "interval_95": pytest.approx(ci)}}
    empty = {"lo": {f: None for f in FACTORS}, "hi": {f: None for f in FACTORS},
             "frac": {f: None for f in FACTORS}, "acceptance": 0.0}      # an LHS whose surrogates match nowhere
    made["versus_lhs"].update(lhs_set=empty, points_to_lhs_tightness=None)
    jsonio.write_json(root / "calibrate" / "calibrate.json", made)
    page = html.unescape(build_report(cfg, root).read_text())
    assert "not compared: the 27-point Latin hypercube's set is empty" in page
    assert table_starting(page, "Calibrated set per round")[-1][2] == fmt(0.0)


def test_a_sequential_profile_heads_with_its_checked_set_the_check_and_the_cost(tmp_path, cfg):
    root = tmp_path / "smoke"                                      # smoke calibrates sequentially
    v = make_results(root, cfg, validation=True)
    lo, hi = dict(zip(FACTORS, (0.15, 0.0, 0.1, 0.0))), dict(zip(FACTORS, (0.25, 0.02, 0.5, 0.1)))
    b = cfg["doe"]["bounds"]
    checked = [{**dict(zip(FACTORS, (0.2, 0.01, 0.3, 0.05))), "bucket_aor_deg": 21.0, "anchor_aor_deg": 30.0,
                "match": k < 6} for k in range(8)]
    (root / "calibrate").mkdir()
    jsonio.write_json(root / "calibrate/calibrate.json", {
        "shape": 2, "points": 13, "runs": 26, "round": 5, "converged": True, "n_init": 8, "batch": 2,
        "seed_sd": {"bucket_aor_deg": 2.09, "anchor_aor_deg": 4.71}, "best": checked[0],
        "set": {"lo": lo, "hi": hi, "frac": {f: (hi[f] - lo[f]) / (b[f][1] - b[f][0]) for f in FACTORS},
                "acceptance": 0.02},
        "set_check": {"checked": 8, "matched": 6, "points": checked}})
    jsonio.write_json(root / "validation/point.json", {"shape": 2, "point": v["optimum"], "rule": "nearest both",
                                                        "set": {"lo": lo, "hi": hi}})
    (root / "logs").mkdir()
    (root / "logs/wall.log").write_text("a 100 start\na 160 calibrate\nb 200 start\nb 230 validate\n")
    page = html.unescape(build_report(cfg, root).read_text())
    summary = json.loads((root / "report/summary.json").read_text())
    assert summary["calibrated_set"]["cc_stat"] == {"lo": 0.15, "hi": 0.25, "verdict": "pinned"}       # 22 % of range
    assert summary["calibrated_set"]["ca_stat"]["verdict"] == "not identified"                         # 89 %
    check = summary["sequential"]["set_check"]
    assert (check["checked"], check["matched"]) == (8, 6)
    assert check["interval_95"] == pytest.approx([0.3491, 0.9681], abs=1e-4)     # Clopper-Pearson, 6 of 8
    assert "6 of 8 points drawn from the calibrated set reproduce both lab angles at fresh seeds" in page
    assert "95 % interval on k/M: 0.35-0.97" in page
    assert summary["paper_method"]["in_calibrated_set"] is True                  # the optimum lies in every interval
    runs = pd.read_csv(root / "runs.csv")
    assert summary["cost"]["cpu_s"] == pytest.approx(3600 * runs["cpu_h"].sum() + 4 * 360.0)   # 2 verify, 2 augers
    assert summary["cost"]["wall_s"] == 90.0 and summary["cost"]["runs"] == len(runs) + 4
    assert "Cost of this run" in page and "0.03 h wall" in page                 # 90 s


def test_the_cost_scales_each_invocation_to_the_budgets_reference_machine(tmp_path, cfg):
    cfg = copy.deepcopy(cfg)
    cfg["profiles"]["smoke"]["budget"] = {"wall_h": 0.05, "stretch_wall_h": 0.02, "reference_cpu_s": 130.0,
                                          "reference_profile": "smoke", "source": "test"}
    root = tmp_path / "smoke"
    make_results(root, cfg, validation=True)
    (root / "logs").mkdir()
    (root / "logs/wall.log").write_text("a 100 start\na 110 reference-run cpu_s=65.0\na 160 calibrate\n"
                                        "b 200 start\nb 230 validate\n")
    build_report(cfg, root)
    b = json.loads((root / "report/summary.json").read_text())["cost"]["budget"]
    assert b["untimed"] == ["b"] and b["wall_s_at_reference"] is None       # b did not time its reference run
    (root / "logs/wall.log").write_text("a 100 start\na 110 reference-run cpu_s=65.0\na 160 calibrate\n"
                                        "b 200 start\nb 205 reference-run cpu_s=130.0\nb 230 validate\n")
    page = html.unescape(build_report(cfg, root).read_text())
    b = json.loads((root / "report/summary.json").read_text())["cost"]["budget"]
    assert b["wall_s_at_reference"] == pytest.approx(60 * 130 / 65 + 30)   # a's machine was twice as fast
    assert b["within"] and not b["within_stretch"]                          # 150 s against 180 s and 72 s
    assert "0.04 h wall on a machine whose reference run" in page and "within the 0.05 h budget" in page
