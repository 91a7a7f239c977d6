"""The diagnosis's expert gap: the policy's logged sticks against the expert's wanted ones."""

from pathlib import Path

import numpy as np
from pymavlink import mavutil

from common.trackfile import load_track
from training.experiments import diagnose
from training.synthlog import write_synthetic_log

TASK1 = Path(__file__).resolve().parents[3] / "configs" / "tracks" / "task1.yaml"


def _synth(tmp_path):
    track, origin = load_track(TASK1)
    path = tmp_path / "flight.tlog"
    flight = write_synthetic_log(path, track, origin, episode_s=(150.0,),
                                 rng=np.random.default_rng(3))  # fmt: skip
    return path, flight


def test_an_expert_that_wants_the_logged_sticks_has_no_gap(tmp_path, monkeypatch):
    """Each frame's label is compared with the expert's decision on that same frame."""
    path, flight = _synth(tmp_path)
    by_t = {round(float(t), 1): u for t, u in zip(flight.t_s[0], flight.sticks[0], strict=True)}
    monkeypatch.setattr("companion.pilots.expert.ExpertPilot.decide",
                        lambda self, f: by_t[round(f.t_s, 1)])  # fmt: skip
    gap = diagnose.expert_gap(str(path), "task1")
    assert gap["frames"] > 1000
    assert all(v < 1e-3 for v in gap["mean_abs_gap"].values()), gap


def test_the_gap_to_the_real_expert_and_the_shares_from_the_log(tmp_path):
    path, _ = _synth(tmp_path)
    gap = diagnose.expert_gap(str(path), "task1")
    # the toy pilot of the synthetic log is not the expert
    assert gap["mean_abs_gap"]["aileron"] > 0.01
    # steep-bank share, counted from the log's own ATTITUDE messages
    conn = mavutil.mavlink_connection(str(path))
    rolls = []
    while (m := conn.recv_match(type="ATTITUDE")) is not None:
        rolls.append(abs(np.degrees(m.roll)))
    share = np.mean(np.array(rolls) > diagnose.STEEP_BANK_DEG)
    assert abs(gap["steep_bank"]["share"] - share) < 0.02
    # the toy flight holds the waypoints' altitude: never low
    assert gap["low"]["share"] == 0 and gap["low"]["policy_elevator"] is None


def test_a_set_whose_inputs_did_not_change_keeps_its_diagnosis(tmp_path, monkeypatch):
    """diagnose.json is reused per set: only a set with a new policy, dataset or flight
    tlog reads its flights again (every tlog otherwise: minutes per set)."""
    from training.experiments.demo_config import EvalTaskConfig
    from training.experiments.study import StudyDir
    from training.experiments.study_config import Recipe, StudyConfig

    cfg = StudyConfig(sets=2, runs_per_task=1, eval_tasks=(EvalTaskConfig("task3", waypoints=2),),
                      recipes=(Recipe("paper"),))  # fmt: skip
    sd = StudyDir(tmp_path)
    recipe, flights = cfg.recipes[0], []
    for j in range(2):
        sd.set_dir(recipe, j).mkdir(parents=True)
        sd.policy(recipe, j).with_suffix(".policy.npz").write_bytes(b"policy %d" % j)
        np.savez(sd.dataset(recipe, j), x=np.zeros((3, 12)))
        tlog = tmp_path / f"set{j}.tlog"
        tlog.write_bytes(b"flight %d" % j)
        flights.append({"recipe": "paper", "set": j, "task": "task3", "seed": 1,
                        "completed": True, "tlog": str(tlog)})  # fmt: skip
    read: list[str] = []
    monkeypatch.setattr(diagnose, "load_policy_file", lambda p: (None, None))
    monkeypatch.setattr(diagnose, "open_loop_mae", lambda net, others: [0.1, 0.2, 0.3])
    monkeypatch.setattr(diagnose, "_trajectory", lambda tlog, task: read.append(tlog))
    monkeypatch.setattr(diagnose, "flight_ood", lambda *a: {"ood_share": 0.0})
    monkeypatch.setattr(diagnose, "expert_gap", lambda *a: {"frames": 0})

    first = diagnose.diagnose(cfg, sd, flights)
    assert len(read) == 2
    assert diagnose.diagnose(cfg, sd, flights) == first and len(read) == 2
    Path(flights[1]["tlog"]).write_bytes(b"set 1 flown again")
    again = diagnose.diagnose(cfg, sd, flights)
    assert read[2:] == [flights[1]["tlog"]]
    assert again["recipes"]["paper"]["sets"][0] == first["recipes"]["paper"]["sets"][0]
    diagnose.diagnose(cfg, sd, flights, fresh=True)
    assert len(read) == 5


def test_a_previous_stick_policys_range_is_read_for_the_state_features():
    """The training range of a 15-input policy (state + previous stick) against a flight's
    12-D states: the state's 12 features are compared, nothing breaks on the width."""
    x = np.zeros((10, 12))
    x[5:, 11] = 2.0  # the second half beyond the range in dist_i_n
    lo, hi = -np.ones(15), np.ones(15)
    got = diagnose.flight_ood("", "task1", lo, hi, (None, {"x": x}))
    assert got["frames"] == 10 and got["ood_share"] == 0.5
    assert got["first_ood_feature"] == "dist_i_n" and got["first_ood_t_s"] == 0.5
    assert (
        got["ood_share"]
        == diagnose.flight_ood("", "task1", lo[:12], hi[:12], (None, {"x": x}))["ood_share"]
    )


def test_the_first_feature_out_of_range_is_the_most_common_and_a_tie_goes_to_the_first_seen():
    assert diagnose.most_common([]) == "-"
    assert diagnose.most_common(["wp_i_y", "dist_i_n", "dist_i_n"]) == "dist_i_n"
    # a tie: the first seen, whatever the string hashing of the process
    assert diagnose.most_common(["wp_i_y", "dist_i_n", "dist_i_n", "wp_i_y"]) == "wp_i_y"
    assert diagnose.most_common(["roll_rate", "wp_i_x", "wp_next_x"]) == "roll_rate"
