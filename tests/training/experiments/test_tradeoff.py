"""``training likeness-curve``: a lever's trade-off from finished studies' figures
(training/experiments/tradeoff.py), on study.json files with known figures."""

import math

import pytest

from common.errors import ConfigError
from common.jsonio import read_json, write_json_atomic
from training import __main__ as cli
from training.experiments import tradeoff

TASKS = [{"task": "task1", "laps": 9, "waypoints": None},
         {"task": "task2", "laps": None, "waypoints": 10}]  # fmt: skip


def _row(completed=4, runs=4, d_bar=1.0, d_tau=1.0, auc=0.9, overshoot=16.0, reaction=0.3):
    return (
        {"runs": runs, "completed": completed, "completion": completed / runs,
         "completion_ci95": [0.5, 1.0]},
        {"d_bar_ratio": d_bar, "d_tau_ratio": d_tau,
         "discriminator": {"auc": auc, "auc_ci95": [auc - 0.05, auc + 0.05]},
         "clone": {"roll_overshoot_deg": {"median": overshoot, "iqr": [0, 0]},
                   "reaction_s": {"median": reaction, "iqr": [0, 0]}},
         "expert": {"roll_overshoot_deg": {"median": 16.0, "iqr": [14.0, 18.0]},
                    "reaction_s": {"median": 0.3, "iqr": [0.2, 0.5]}}},
    )  # fmt: skip


def _study(tmp_path, name, rows: dict, seeds=(11100, 11101), pooled=0.85):
    """A study.json with ``rows``: recipe -> {task: _row(...)}."""
    recipes, likeness = {}, {}
    for recipe, per_task in rows.items():
        recipes[recipe] = {"tasks": {t: r[0] for t, r in per_task.items()}}
        likeness[recipe] = {"tasks": {t: r[1] for t, r in per_task.items()},
                            "all_tasks": {"auc": pooled, "auc_ci95": [pooled - 0.03, pooled + 0.03]}}  # fmt: skip
    path = tmp_path / name / "study.json"
    path.parent.mkdir(parents=True)
    write_json_atomic(path, {"tasks": TASKS, "eval_seeds": list(seeds), "seed_range": "dev",
                             "command": f"python -m training study --run-dir {name}",
                             "recipes": recipes, "likeness": {"recipes": likeness}})  # fmt: skip
    return path


def test_goals_are_checked_per_task_with_known_answers(tmp_path):
    s = _study(tmp_path, "a", {
        "base": {"task1": _row(), "task2": _row(completed=3, d_bar=0.6, d_tau=1.6, auc=0.6,
                                                overshoot=13.0, reaction=0.5)},
    })  # fmt: skip
    p = tradeoff.point_figures(read_json(s), "base")
    g1, g2 = p["tasks"]["task1"]["goals"], p["tasks"]["task2"]["goals"]
    assert g1 == {"completion": True, "d_bar_ratio": True, "d_tau_ratio": True, "auc": False,
                  "roll_overshoot_deg": True, "reaction_s": True}  # fmt: skip
    # 3/4 < 95 %; 0.6 < 0.67; 1.6 > 1.5; AUC 0.6 <= 0.65; 13 below [14, 18]; 0.5 on the IQR's edge
    assert g2 == {"completion": False, "d_bar_ratio": False, "d_tau_ratio": False, "auc": True,
                  "roll_overshoot_deg": False, "reaction_s": True}  # fmt: skip
    assert (p["goals_met"], p["goals_checked"]) == (5 + 2, 12)


def test_a_missing_figure_meets_no_goal(tmp_path):
    row = _row()
    row[1]["d_tau_ratio"] = math.nan  # written as null
    row[1]["clone"]["reaction_s"]["median"] = math.nan
    s = _study(tmp_path, "a", {"base": {"task1": row, "task2": _row()}})
    p = tradeoff.point_figures(read_json(s), "base")["tasks"]["task1"]
    assert math.isnan(p["d_tau_ratio"]) and p["goals"]["d_tau_ratio"] is False
    assert p["goals"]["reaction_s"] is None  # not checked, not counted
    assert tradeoff.point_figures(read_json(s), "base")["goals_checked"] == 11


def test_points_from_two_studies_on_the_same_flights(tmp_path):
    a = _study(tmp_path, "a", {"base": {"task1": _row(auc=0.92), "task2": _row()}}, pooled=0.92)
    b = _study(tmp_path, "b", {"delay": {"task1": _row(auc=0.87), "task2": _row()}}, pooled=0.85)
    pts = [tradeoff.parse_point("0=base", str(a)), tradeoff.parse_point(f"0.2=delay@{b}", str(a))]
    curve = tradeoff.build_curve(pts, "perception delay s")
    assert curve["numeric"] and [p["setting"] for p in curve["points"]] == [0.0, 0.2]
    assert [p["tasks"]["task1"]["auc"] for p in curve["points"]] == [0.92, 0.87]
    assert [p["auc_pooled"] for p in curve["points"]] == [0.92, 0.85]
    assert set(curve["studies"]) == {str(a), str(b)}
    text = tradeoff.markdown(curve, "CMD")
    assert "| 0.2 | delay |" in text and "python -m training study --run-dir b" in text


def test_bad_points_are_refused(tmp_path):
    a = _study(tmp_path, "a", {"base": {"task1": _row(), "task2": _row()}})
    other = _study(tmp_path, "b", {"x": {"task1": _row(), "task2": _row()}}, seeds=(21000, 21001))
    for text in ["base", "=base", "0=", "0=base@"]:
        with pytest.raises(ConfigError, match="SETTING=RECIPE"):
            tradeoff.parse_point(text, str(a))
    with pytest.raises(ConfigError, match="no --study"):
        tradeoff.parse_point("0=base", None)
    cases = [
        ([("0", "base", str(a))], "at least two"),
        ([("0", "base", str(a)), ("0", "base", str(a))], "same setting"),
        ([("0", "base", str(a)), ("1", "nope", str(a))], "no recipe 'nope'"),
        ([("0", "base", str(a)), ("1", "x", str(other))], "different tasks or seeds"),
        ([("0", "base", str(a)), ("1", "base", str(tmp_path / "none.json"))], "no such study"),
    ]
    for pts, match in cases:
        with pytest.raises(ConfigError, match=match):
            tradeoff.build_curve(pts, "lever")


def test_a_study_without_the_expert_row_is_named(tmp_path):
    a = _study(tmp_path, "a", {"base": {"task1": _row(), "task2": _row()}})
    data = read_json(a)
    data["likeness"] = {}
    write_json_atomic(a, data)
    with pytest.raises(ConfigError, match="expert_row"):
        tradeoff.point_figures(read_json(a), "base")


def test_the_cli_writes_the_curve_and_fails_cleanly(tmp_path, capsys):
    a = _study(tmp_path, "a", {"base": {"task1": _row(), "task2": _row()},
                               "delay": {"task1": _row(d_tau=1.2), "task2": _row()}})  # fmt: skip
    out = tmp_path / "curve"
    argv = ["likeness-curve", "--study", str(a), "--point", "0=base", "--point", "0.2=delay",
            "--lever", "delay s", "--out", str(out)]  # fmt: skip
    assert cli.main(argv) == 0
    assert {p.name for p in out.iterdir()} == {"curve.json", "CURVE.md", "curve.png"}
    assert read_json(out / "curve.json")["points"][1]["tasks"]["task1"]["d_tau_ratio"] == 1.2
    assert cli.main([*argv[:-2], "--out", str(tmp_path / "bad"), "--point", "0.3=nope"]) == 1
    assert not (tmp_path / "bad").exists()  # nothing written for a refused curve
    with pytest.raises(SystemExit) as exc:
        cli.main(["likeness-curve", "--help"])
    assert exc.value.code == 0 and "SETTING=RECIPE" in capsys.readouterr().out


def test_one_frame_read_two_ways_is_inside_the_range_and_a_frame_less_is_not(tmp_path):
    """Reaction times are differences of ms stamps: one frame is 0.0999999999999 for one flight
    and 0.1000000000001 for another; the same frame meets the goal, a frame less does not."""
    same = _row(reaction=0.09999999999990905)
    same[1]["expert"]["reaction_s"]["iqr"] = [0.10000000000013642, 0.7]
    less = _row(reaction=0.0)
    less[1]["expert"]["reaction_s"]["iqr"] = [0.10000000000013642, 0.7]
    s = _study(tmp_path, "a", {"same": {"task1": same}, "less": {"task1": less}})
    study = read_json(s)
    assert tradeoff.point_figures(study, "same")["tasks"]["task1"]["goals"]["reaction_s"] is True
    assert tradeoff.point_figures(study, "less")["tasks"]["task1"]["goals"]["reaction_s"] is False
