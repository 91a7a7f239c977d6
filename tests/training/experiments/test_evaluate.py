"""training.experiments.evaluate and .scoring: scoring one flight and aggregating runs (eq. 12, bootstrap spread)."""

from __future__ import annotations

import numpy as np
import pytest

from common.errors import BcpilotError
from training.experiments.evaluate import evaluation_specs, pilot_arg, task_path
from training.experiments.scoring import aggregate


def _run(name, dists, completed=True, tau=None):
    r = {
        "name": name,
        "seed": 0,
        "completed": completed,
        "exit_reason": "completed" if completed else "vehicle emergency",
        "waypoints_passed": len(dists),
        "laps": len(dists) // 5,
        "passing_distances_m": list(dists),
        "d_bar_m": float(np.mean(dists)) if dists else float("nan"),
        "alt_min_m": 1500.0,
        "alt_max_m": 1550.0,
    }
    if not completed:
        r["failure"] = "crash: altitude below floor"
    if tau is not None:
        r["d_tau_m"] = tau
    return r


def test_aggregate_pools_all_passes():
    runs = [
        _run("a", [10, 20, 30, 40, 50], tau=100.0),
        _run("b", [100.0], completed=False, tau=300.0),
    ]
    agg = aggregate(runs, seed=1)
    assert agg["d_bar_m"] == pytest.approx(np.mean([10, 20, 30, 40, 50, 100]))
    assert agg["runs"] == 2 and agg["completed_runs"] == 1
    assert agg["waypoints_passed"] == 6
    assert agg["d_tau_m"] == pytest.approx(200.0)
    assert agg["failures"] == [{"name": "b", "seed": 0, "reason": "crash: altitude below floor"}]
    assert 0 < agg["d_bar_bootstrap_std_m"] < 40
    # the spread is reproducible from its seed
    assert aggregate(runs, seed=1)["d_bar_bootstrap_std_m"] == agg["d_bar_bootstrap_std_m"]


def test_aggregate_of_runs_that_passed_nothing():
    agg = aggregate([_run("a", [], completed=False)], seed=0)
    assert np.isnan(agg["d_bar_m"]) and agg["waypoints_passed"] == 0


def test_specs_differ_only_by_seed():
    specs = evaluation_specs(
        pilot="expert", task="task1", out_dir="/tmp/x", runs=3, seed0=1000, laps=2
    )
    assert [s.seed for s in specs] == [1000, 1001, 1002]
    assert len({s.name for s in specs}) == 3
    assert {(s.pilot, s.track, s.laps, s.max_sim_s) for s in specs} == {
        (specs[0].pilot, specs[0].track, 2, specs[0].max_sim_s)
    }
    assert specs[0].max_sim_s > 2 * 75_000 / 300  # room for two laps at ~280 m/s


def test_bad_task_and_model_are_named(tmp_path):
    with pytest.raises(BcpilotError, match="unknown task 'task9'"):
        task_path("task9")
    with pytest.raises(BcpilotError, match="no policy file"):
        pilot_arg(str(tmp_path / "model.pt"))
    assert pilot_arg("expert") == "expert"


def test_far_passes_are_not_reached():
    from training.experiments.scoring import REACHED_M, count_reached

    assert count_reached([10.0, REACHED_M, REACHED_M + 1, 17000.0, None]) == 2
    agg = aggregate([_run("a", [50.0, 60.0, 16000.0])], seed=0)
    assert agg["waypoints_passed"] == 3 and agg["waypoints_reached"] == 2


def test_score_run_carries_the_companions_envelope_events(tmp_path):
    from common.trackfile import load_track
    from training.experiments.scoring import score_run

    track, origin = load_track("configs/tracks/task1.yaml")
    events = {"bank": 2, "pitch": 0, "altitude": 1}
    record = {
        "spec": {"name": "x", "seed": 3},
        "exit_code": 4,
        "exit_reason": "vehicle emergency",
        "wall_s": 1.0,
        "tlog": str(tmp_path / "missing.tlog"),
        "summary": {"passes": [], "envelope": {"protect": False, "events": events}},
    }
    out = score_run(record, track, None, origin)
    assert out["envelope_events"] == events and not out["completed"]


def test_vehicle_alerts_from_columns_equal_pymavlinks_reading(tmp_path):
    """Issue 18: the failure reason is read from the tlog's cached columns, not by a second
    pymavlink pass; on a log written by our own writer both readings agree."""
    from pymavlink import mavutil
    from pymavlink.dialects.v20 import ardupilotmega as mavlink2

    from common.tlog import TlogWriter
    from training.experiments.scoring import vehicle_alerts

    path = tmp_path / "alerts.tlog"
    texts = [(1, 2, "crashed: below the floor"), (1, 6, "info only"), (2, 1, "not the vehicle"),
             (1, 4, "rejected 3 overrides"), (1, 0, "x" * 50)]  # fmt: skip
    with TlogWriter(path) as w:
        for i, (sysid, severity, text) in enumerate(texts):
            mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
            hb = mav.heartbeat_encode(1, 3, 0, 0, 3)
            w.write(hb.pack(mav), t_unix_s=1e9 + i)
            st = mav.statustext_encode(severity, text.encode())
            w.write(st.pack(mav), t_unix_s=1e9 + i + 0.5)
    conn = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    ref = []
    while (m := conn.recv_match(type="STATUSTEXT")) is not None:
        if m.get_srcSystem() == 1 and m.severity <= 4:
            ref.append(m.text)
    assert vehicle_alerts(path) == ref == ["crashed: below the floor", "rejected 3 overrides",
                                           "x" * 50]  # fmt: skip
    assert vehicle_alerts(path) == ref  # again, from the cache beside it
    assert path.with_name(path.name + ".columns.npz").is_file()
