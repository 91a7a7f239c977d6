"""The report's transfer part (issue 20): every target aircraft gets its section and its
figure, with zero-shot A drawn as the bar to beat. Synthetic records here (what
``transfer.run_transfer`` writes); the real ones are drawn in test_demo_quick.py."""

import json
from types import SimpleNamespace

from training.experiments import plots, report, report_figures


def _point(epoch: int, d: float) -> dict:
    agg = {"d_bar_m": d, "d_bar_bootstrap_std_m": 2.0, "d_tau_m": d * 2, "d_tau_std_m": 3.0,
           "runs": 2, "completed_runs": 2, "waypoints_reached": 6, "waypoints_passed": 6}  # fmt: skip
    return {"epoch": epoch, "aggregate": agg, "train_loss": 0.1, "val_loss": 0.2}


def _record(name: str, zero: float) -> dict:
    return {"aircraft": name, "max_waypoints": 3,
            "curves": {"A": [_point(0, zero), _point(5, zero - 5)], "B": [_point(5, zero + 50)]}}  # fmt: skip


def test_every_target_is_read_and_the_zero_shot_line_is_drawn(tmp_path):
    rd = SimpleNamespace(transfer=tmp_path / "05_transfer")
    for name, zero in (("f15", 60.0), ("f16_heavy_sluggish", 21.0)):
        (rd.transfer / name).mkdir(parents=True)
        (rd.transfer / name / "transfer.json").write_text(json.dumps(_record(name, zero)))
    top = {**_record("f15", 60.0), "targets": {
        "f15": {"transfer_json": str(rd.transfer / "f15" / "transfer.json")},
        "f16_heavy_sluggish": {"transfer_json": "/moved/elsewhere.json"}}}  # fmt: skip
    targets = report_figures.transfer_targets(rd, top)
    assert list(targets) == ["f15", "f16_heavy_sluggish"]  # a moved run: found beside it
    assert targets["f16_heavy_sluggish"]["curves"]["A"][0]["aggregate"]["d_bar_m"] == 21.0
    old = _record("f15", 60.0)  # a single-target record from before the list of targets
    assert list(report_figures.transfer_targets(rd, old)) == ["f15"]
    assert report_figures.transfer_targets(rd, None) == {}
    t = targets["f16_heavy_sluggish"]
    png = plots.transfer_plot(tmp_path / "t.png", t["curves"], 3, zero_shot=t["curves"]["A"][0])
    assert png.is_file() and png.stat().st_size > 10_000


def test_the_section_states_zero_shot_against_the_last_epoch_and_the_selection():
    rec = _record("f15", 60.0)
    rec.update(fdm_comparison={}, expert={"aggregate": _point(0, 30.0)["aggregate"]},
               config={"runs": 2}, selection={"seeds": [9000, 9001], "kept": "A"},
               final_policy="05_transfer/f15/final.pt")  # fmt: skip
    for p in rec["curves"]["A"] + rec["curves"]["B"]:
        p["runs"] = [{"passing_distances_m": [10.0, 20.0, 30.0]}] * 2
    text = "\n".join(report._transfer_section(rec))
    assert "f15" in text and "Zero-shot" in text and "A at epoch 5" in text
    assert "kept **A**" in text and "05_transfer/f15/final.pt" in text


def test_the_section_states_the_zero_shot_verdicts_and_the_final_tasks():
    from training.experiments import transfer

    rec = _record("f15", 60.0)
    rec["curves"]["A"].append(_point(10, 90.0))
    rec.update(fdm_comparison={}, expert={"aggregate": _point(0, 30.0)["aggregate"]},
               config={"runs": 2}, against_zero_shot=transfer.compare_zero_shot(rec["curves"]))  # fmt: skip
    fail = {"name": "task2_01", "reason": "left the altitude band"}
    rec["final_tasks"] = {
        "task1": {"aggregate": {**_point(0, 20.0)["aggregate"], "failures": []}},
        "task2": {"aggregate": {**_point(0, 25.0)["aggregate"], "completed_runs": 1,
                                "failures": [fail]}},
    }  # fmt: skip
    for p in rec["curves"]["A"] + rec["curves"]["B"]:
        p["runs"] = [{"passing_distances_m": [10.0, 20.0, 30.0]}] * 2
    text = "\n".join(report._transfer_section(rec))
    assert "worse at 10" in text and "better at 1 of 2 epochs (5)" not in text
    assert "**worse**" in text  # the last epoch (10) is the verdict the goal reads
    assert "Runs completed: zero-shot 2/2, A at the flown epochs 4/4." in text
    assert "| task2 | 1/2 |" in text and "left the altitude band" in text
    assert "3/4 runs completed (75 %)" in text
