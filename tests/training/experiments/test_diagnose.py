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
