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

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("demo") / "quick"
    res = subprocess.run(
        [sys.executable, "-m", "training", "demo", "--quick", "--run-dir", str(run_dir)],
        capture_output=True,
        text=True,
        timeout=900,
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
        "REPORT.md",
        "timings.json",
    ):
        assert (quick_run / rel).is_file(), rel
    timings = read_json(quick_run / "timings.json")
    assert set(timings) == {"demos", "dataset", "train", "eval", "transfer", "report"}


def test_report_structure_and_figures(quick_run):
    text = (quick_run / "REPORT.md").read_text()
    for heading in (
        "## How to reproduce",
        "## Results beside the paper",
        "## Dataset",
        "## Per-task runs",
        "## Transfer to a second FDM",
        "## Figures",
        "## Departures from the paper",
    ):
        assert heading in text, heading
    for name in ("fig_trajectory_task1", "fig_attitude_task1", "fig_transfer", "fig_fdm"):
        png = quick_run / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"figures/{name}.png" in text


def test_numbers_come_from_the_flights(quick_run):
    """Recompute d-bar from each flight's own companion summary and compare with eval.json,
    and check the report prints the expert's value computed from the demonstration runs."""
    ev = read_json(quick_run / "04_eval" / "eval.json")
    for res in ev["tasks"].values():
        all_d = []
        for r in res["runs"]:
            summary = json.loads(Path(r["tlog"]).with_suffix(".summary.json").read_text())
            d = [p["min_distance_m"] for p in summary["passes"]]
            assert r["waypoints_passed"] == len(d)
            if d:
                assert r["d_bar_m"] == pytest.approx(np.mean(d))
            all_d += d
            assert Path(r["tlog"]).stat().st_size > 0
        if all_d:
            assert res["aggregate"]["d_bar_m"] == pytest.approx(np.mean(all_d))
    demos = read_json(quick_run / "01_demos" / "demos.json")
    d = [
        p["min_distance_m"]
        for r in demos["runs"]
        for p in json.loads(
            Path(
                r["summary_path"]
                if "summary_path" in r
                else Path(r["tlog"]).with_suffix(".summary.json")
            ).read_text()
        )["passes"]
    ]
    expected = f"{np.mean(d):.1f}"
    assert f"| expert d̄ (task 1) | 43.95 m | {expected} ±" in (quick_run / "REPORT.md").read_text()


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
