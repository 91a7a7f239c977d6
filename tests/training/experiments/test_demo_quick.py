"""``python -m training demo --quick`` end to end: the report's structure, and its
numbers traced back to the flights that made them (real bridge + companion processes)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from common.jsonio import read_json
from common.trackfile import load_track
from training.experiments.scoring import flight_trajectory

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("demo") / "quick"
    res = subprocess.run(
        [sys.executable, "-m", "training", "demo", "--quick", "--run-dir", str(run_dir)],
        capture_output=True,
        text=True,
        timeout=2400,  # 19 min measured on 2 cores at load 6-11 (2026-12-17), with the bcpilot study
    )
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "stage timings" in res.stdout and "report:" in res.stdout
    return run_dir


def test_every_stage_left_its_artefacts(quick_run):
    for rel in (
        "01_demos/demos.json",
        "02_dataset/dataset.npz",
        "03_policy/policy.pt",
        "03_policy/policy.policy.npz",
        "04_eval/eval.json",
        "05_transfer/transfer.json",
        "06_study/study.json",
        "06_study/study.png",
        "06_study/STUDY.md",
        "06_study/expert_flights.json",
        "06_study/likeness.json",
        "06_study/likeness_bcpilot.png",
        "REPORT.md",
        "timings.json",
    ):
        assert (quick_run / rel).is_file(), rel
    timings = read_json(quick_run / "timings.json")
    assert set(timings) == {"demos", "dataset", "train", "eval", "study", "transfer", "report"}


def test_report_structure_and_figures(quick_run):
    text = (quick_run / "REPORT.md").read_text()
    for heading in (
        "## How to reproduce",
        "## Reliability over demonstration sets (the headline)",
        "## Results beside the paper (one demonstration set)",
        "## Dataset",
        "## Per-task runs",
        "## Transfer to a second FDM",
        "## Figures",
        "## Departures from the paper",
    ):
        assert heading in text, heading
    # each target's kept policy flew the final tasks there, and the report says so
    tr = read_json(quick_run / "05_transfer" / "transfer.json")
    for ac, summary in tr["targets"].items():
        assert set(summary["final_tasks"]) == {"task1", "task2", "task3"}, ac
        assert summary["against_zero_shot"]["last_epoch_verdict"] in ("better", "within", "worse")
    assert text.count("The kept final policy on the target's evaluation tasks") == 2
    for name in ("fig_trajectory_task1", "fig_attitude_task1", "fig_transfer", "fig_fdm"):
        png = quick_run / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"figures/{name}.png" in text


def test_numbers_come_from_the_flights(quick_run):
    """Rebuild every flight from its own tlog with the shared pipeline: the waypoints it
    passed must match what eval.json reports, and the report's expert d-bar must be the
    mean of the demonstration flights' passing distances."""
    track, _ = load_track("configs/tracks/task1.yaml")
    demos = read_json(quick_run / "01_demos" / "demos.json")
    ev = read_json(quick_run / "04_eval" / "eval.json")
    flights = demos["runs"] + [r for res in ev["tasks"].values() for r in res["runs"]]
    for r in flights:
        if (
            not r["tlog"].endswith(".tlog")
            or "task1" not in r["tlog"]
            and "expert" not in r["tlog"]
        ):
            continue  # task-1 flights only: the track rebuilt here is task 1
        cols = flight_trajectory(r["tlog"], track)
        assert len(cols["t_s"]) > 0
        assert int(cols["waypoint_k"].max()) in (r["waypoints_passed"], r["waypoints_passed"] - 1)
    passed = [r["waypoints_passed"] for r in demos["runs"]]
    assert all(n >= 5 for n in passed), passed  # every demonstration flew its lap
    d = [
        p["min_distance_m"]
        for r in demos["runs"]
        for p in json.loads(Path(r["tlog"]).with_suffix(".summary.json").read_text())["passes"]
    ]
    assert len(d) == sum(passed)
    expected = f"{np.mean(d):.1f}"
    assert f"| expert d̄ (task 1) | 43.95 m | {expected} ±" in (quick_run / "REPORT.md").read_text()
    for res in ev["tasks"].values():
        pooled = [x for r in res["runs"] for x in r["passing_distances_m"]]
        if pooled:
            assert res["aggregate"]["d_bar_m"] == pytest.approx(np.mean(pooled))
        else:
            assert res["aggregate"]["d_bar_m"] is None  # NaN is written as null


def test_study_numbers_trace_to_its_flights(quick_run):
    """Every count and d-bar of the study's table is recomputed here from the flights'
    own tlogs and companion summaries."""
    res = read_json(quick_run / "06_study" / "study.json")
    flights = read_json(quick_run / "06_study" / "flights.json")["flights"]
    tracks = {t: load_track(f"configs/tracks/{t}.yaml") for t in ("task1", "task2", "task3")}
    for f in flights:
        track, origin = tracks[f["task"]]
        cols = flight_trajectory(f["tlog"], track, origin)
        passes = json.loads(Path(f["tlog"]).with_suffix(".summary.json").read_text())["passes"]
        assert len(passes) == f["waypoints_passed"]
        assert int(cols["waypoint_k"].max()) in (len(passes), len(passes) - 1)
        if passes:
            assert f["d_bar_m"] == pytest.approx(np.mean([p["min_distance_m"] for p in passes]))
    for name, row in res["recipes"].items():
        for task, s in row["tasks"].items():
            mine = [f for f in flights if f["recipe"] == name and f["task"] == task]
            assert s["runs"] == len(mine) == res["sets"] * res["runs_per_task"]
            assert s["completed"] == sum(f["completed"] for f in mine)
            for ps in s["per_set"]:
                done = [f["d_bar_m"] for f in mine if f["set"] == ps["set"] and f["completed"]]
                if done:
                    assert ps["d_bar_completed_m"] == pytest.approx(np.mean(done))
                else:
                    assert ps["d_bar_completed_m"] is None  # NaN is written as null
    text = (quick_run / "REPORT.md").read_text()
    s1 = res["recipes"]["bcpilot"]["tasks"]["task1"]
    assert f"| bcpilot | task1, 3 waypoints | {s1['completed']}/{s1['runs']} (" in text


def test_the_report_leads_with_the_default_recipe_and_its_likeness(quick_run):
    """Issue 19: the quick study flies the default recipe (bcpilot), the expert flies the
    same evaluation flights, and REPORT.md opens with bcpilot's completion and its
    "flies like its pilot" figures, which trace to the flights."""
    res = read_json(quick_run / "06_study" / "study.json")
    assert "bcpilot" in res["recipes"]
    text = (quick_run / "REPORT.md").read_text()
    lead = text.split("## How to reproduce")[0]
    assert "**The default recipe, `bcpilot`**" in lead and "AUC" in lead
    for t, s in res["recipes"]["bcpilot"]["tasks"].items():
        assert f"{t} {s['completed']}/{s['runs']}" in lead
    assert "## Flies like its pilot" in text and "06_study/likeness_bcpilot.png" in text
    assert "## Flies like its pilot" in (quick_run / "06_study" / "STUDY.md").read_text()
    png = quick_run / "06_study" / "likeness_bcpilot.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    clones = read_json(quick_run / "06_study" / "flights.json")["flights"]
    experts = read_json(quick_run / "06_study" / "expert_flights.json")["flights"]
    assert {(f["task"], f["seed"]) for f in experts} == {(f["task"], f["seed"]) for f in clones}
    assert all(f["recipe"] == "expert" and "/expert/" in f["tlog"] for f in experts)
    lk = res["likeness"]["recipes"]["bcpilot"]["tasks"]
    for t, s in lk.items():
        done = [f["d_bar_m"] for f in clones
                if f["recipe"] == "bcpilot" and f["task"] == t and f["completed"]]  # fmt: skip
        assert s["clone_d_bar_m"] == pytest.approx(done)
        assert s["flights"]["clone"] == len(done)
        assert s["expert_d_bar_m"] == pytest.approx(
            [f["d_bar_m"] for f in experts if f["task"] == t and f["completed"]]
        )
        auc = s["discriminator"]["auc"]
        assert auc is None or 0.0 <= auc <= 1.0  # None: too few completed flights (NaN)


def test_a_sampling_row_flies_the_default_s_own_training(quick_run):
    """The quick study's bcpilot_ar1_offset row (policy_of: bcpilot) trains nothing: each set's
    folder holds only its export, whose networks are bcpilot's and whose sampling record
    carries the fitted noise; its flights and likeness figures stand beside bcpilot's."""
    from companion.policies import BCPolicy

    study = quick_run / "06_study"
    res = read_json(study / "study.json")
    assert {"bcpilot", "bcpilot_ar1_offset"} <= set(res["recipes"])
    for j in range(res["sets"]):
        mine = study / "bcpilot_ar1_offset" / f"set{j}"
        assert sorted(p.name for p in mine.iterdir() if p.is_file()) == [
            "policy.policy.npz", "train.key.json", "train.log"]  # fmt: skip
        with np.load(mine / "policy.policy.npz") as a, \
                np.load(study / "bcpilot" / f"set{j}" / "dagger" / "policy.policy.npz") as b:  # fmt: skip
            assert set(a.files) == set(b.files)
            assert all(np.array_equal(a[k], b[k]) for k in a.files if k != "meta")
            meta = json.loads(str(a["meta"]))
        noise = meta["sampling"]["noise"]
        assert len(noise["sigma"]) == 3 and min(noise["sigma"]) > 0 and len(noise["offset"]) == 3
        assert BCPolicy(mine / "policy.policy.npz") is not None  # the companion takes it
    flights = read_json(study / "flights.json")["flights"]
    noisy = [f for f in flights if f["recipe"] == "bcpilot_ar1_offset"]
    assert len(noisy) == res["sets"] * res["runs_per_task"] * 3
    assert all("/bcpilot_ar1_offset/" in f["tlog"] for f in noisy)
    assert "bcpilot_ar1_offset" in res["likeness"]["recipes"]


def test_a_trade_off_curve_reads_the_study_s_own_figures(quick_run, tmp_path):
    """``training likeness-curve`` on the quick study's two rows (categorical settings): each
    point carries that row's completion and likeness figures from study.json, and the
    table, the JSON and the PNG are written."""
    study = quick_run / "06_study" / "study.json"
    out = tmp_path / "curve"
    res = subprocess.run(
        [sys.executable, "-m", "training", "likeness-curve", "--study", str(study),
         "--point", "mean=bcpilot", "--point", "ar1=bcpilot_ar1_offset",
         "--lever", "sampling", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    curve = read_json(out / "curve.json")
    res_study = read_json(study)
    assert [p["recipe"] for p in curve["points"]] == ["bcpilot", "bcpilot_ar1_offset"]
    assert not curve["numeric"] and [p["setting"] for p in curve["points"]] == ["mean", "ar1"]
    for p in curve["points"]:
        lk = res_study["likeness"]["recipes"][p["recipe"]]
        for t, row in p["tasks"].items():
            assert row["completed"] == res_study["recipes"][p["recipe"]]["tasks"][t]["completed"]
            want = lk["tasks"][t]["d_tau_ratio"]
            assert row["d_tau_ratio"] == want or (want is None and row["d_tau_ratio"] is None)
        assert p["auc_pooled"] == lk["all_tasks"]["auc"] or lk["all_tasks"]["auc"] is None
    text = (out / "CURVE.md").read_text()
    assert "| mean | bcpilot |" in text and "| ar1 | bcpilot_ar1_offset |" in text
    assert (out / "curve.png").read_bytes()[:4] == b"\x89PNG"


def test_stage_rerun_alone(quick_run):
    """The report stage re-runs alone from the previous stages' files."""
    report = quick_run / "REPORT.md"
    report.unlink()
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "training",
            "demo",
            "--quick",
            "--run-dir",
            str(quick_run),
            "--stages",
            "report",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert report.is_file()


def test_a_rerun_keeps_the_work_already_done(quick_run):
    """Every stage again in the same folder: no flight is flown and nothing is trained again
    (the tlogs and checkpoints are untouched, the flight records the same)."""
    # the transfer study's checkpoints, per target aircraft (05_transfer/NAME/...)
    transfer = sorted(quick_run.glob("05_transfer/*/**/*.pt"))
    assert {p.relative_to(quick_run).parts[1] for p in transfer} == {"f15", "f16_heavy_sluggish"}
    files = [quick_run / "03_policy" / "policy.pt", *transfer,
             *sorted(quick_run.glob("0[1456]_*/**/*.tlog"))]  # fmt: skip
    assert len(files) > 10
    stamps = {p: p.stat().st_mtime_ns for p in files}
    stores = sorted(quick_run.glob("**/flights.json"))
    records = {p: read_json(p)["flights"] for p in stores}
    res = subprocess.run(
        [sys.executable, "-m", "training", "demo", "--quick", "--run-dir", str(quick_run),
         "--stages", "demos,dataset,train,eval,study,transfer"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    assert {p: p.stat().st_mtime_ns for p in files} == stamps
    assert {p: read_json(p)["flights"] for p in stores} == records
    assert "kept" in res.stderr
