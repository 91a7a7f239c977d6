"""baselines.compare's summary and the REPORT.md section that shows it (main environment only:
no flight, no training; the eval and training records are written by hand)."""

import argparse
import json
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from baselines import compare  # noqa: E402
from training.experiments.demo_config import DemoConfig  # noqa: E402
from training.experiments.report import _baselines_section  # noqa: E402


def _run(name, seed, completed, d_bar, d_tau=None, failure=None):
    r = {"name": name, "seed": seed, "completed": completed, "d_bar_m": d_bar,
         "exit_reason": "completed" if completed else "crashed"}  # fmt: skip
    if d_tau is not None:
        r["d_tau_m"] = d_tau
    if failure:
        r["failure"] = failure
    return r


@pytest.fixture
def run_dir(tmp_path):
    """A finished comparison: imitation BC flown on task 1 (one of two runs completed) and
    task 3, bcpilot BC on task 1, training records beside them."""
    ev = tmp_path / "eval"
    for policy, task, runs in [
        ("imitation_bc", "task1", [_run("a", 11000, True, 50.0, 200.0),
                                   _run("b", 11001, False, 900.0, 999.0, "crash at t = 3 s")]),
        ("imitation_bc", "task3", [_run("a", 11000, True, 30.0), _run("b", 11001, True, 40.0)]),
        ("bcpilot_bc", "task1", [_run("a", 11000, True, 20.0, 100.0), _run("b", 11001, True, 40.0, 300.0)]),
    ]:  # fmt: skip
        (ev / policy).mkdir(parents=True, exist_ok=True)
        (ev / policy / f"eval_{task}.json").write_text(json.dumps({"runs": runs}))
    (tmp_path / "imitation").mkdir()
    (tmp_path / "imitation" / "imitation_bc.train.json").write_text('{"train_wall_s": 321.0}')
    (tmp_path / "bcpilot_dagger" / "round0").mkdir(parents=True)
    (tmp_path / "bcpilot_dagger" / "round0" / "policy.history.json").write_text('{"time_s": [0, 1, 222.5]}')  # fmt: skip
    return tmp_path


def test_summary_rows_count_completed_runs_only(run_dir):
    args = argparse.Namespace(demo_seed=10000, eval_seed=11000, runs=2, dagger_seed=12000,
                              imitation_seed=0, dagger_rounds=3)  # fmt: skip
    res = compare.summarise(run_dir, {}, args)
    rows = {(r["policy"], r["task"]): r for r in res["rows"]}
    assert set(rows) == {
        ("imitation BC", "task1"),
        ("imitation BC", "task3"),
        ("bcpilot BC", "task1"),
    }
    r = rows["imitation BC", "task1"]
    assert (r["completed"], r["runs"]) == (1, 2)
    assert r["d_bar_completed_m"] == 50.0 and r["d_tau_completed_m"] == 200.0
    assert r["failures"] == ["crash at t = 3 s"] and r["train_wall_s"] == 321.0
    assert rows["imitation BC", "task3"]["d_tau_completed_m"] is None  # task 3 has no tau*
    assert rows["bcpilot BC", "task1"]["d_bar_completed_m"] == 30.0
    assert rows["bcpilot BC", "task1"]["train_wall_s"] == 222.5
    assert res["eval_seeds"] == [11000, 11001]
    table = compare.markdown_table(res)
    assert table[0].startswith("| policy | task | completed |")
    assert (
        "| imitation BC | task1, 9 laps | 1/2 | 50 m | 200 m | 321 s | crash at t = 3 s |" in table
    )
    assert "| imitation BC | task3, 10 waypoints | 2/2 | 35 m | n/a | 321 s | - |" in table


def test_report_shows_the_table_when_present(run_dir):
    args = argparse.Namespace(demo_seed=10000, eval_seed=11000, runs=2, dagger_seed=12000,
                              imitation_seed=0, dagger_rounds=3)  # fmt: skip
    res = compare.summarise(run_dir, {}, args)
    res["table"] = compare.markdown_table(res)
    path = run_dir / "baselines.json"
    path.write_text(json.dumps(res))
    section = _baselines_section(DemoConfig(baselines=str(path)))
    assert section[0] == "## Baselines: the imitation library (one demonstration set)"
    assert res["table"][2] in section
    assert _baselines_section(DemoConfig(baselines=str(run_dir / "absent.json"))) == []
    assert _baselines_section(DemoConfig()) == []


def test_unknown_stage_is_refused(tmp_path, caplog):
    assert compare.main(["--run-dir", str(tmp_path), "--stages", "summary,fly"]) == 1
    assert "unknown stages ['fly']" in caplog.text
