"""WaypointReward against the pipeline's sequencer and hand-worked values (pure, no FDM)."""

import math

import numpy as np
import pytest

from envs.reward import RewardConfig, WaypointReward, departure
from flightmath.frames import rotation_global_to_body
from flightmath.sequencer import WaypointSequencer
from flightmath.tracks import Track
from training.experiments.scoring import DEPARTURE_ALT_BAND_M, REACHED_M

TRACK = Track(
    name="two",
    waypoints_enu=np.array([[0.0, 2000.0, 1000.0], [0.0, 4000.0, 1000.0]]),
    closed=False,
    leg_m=2000.0,
)


def fly_north(offset_east_m: float, n: int = 40, step_m: float = 100.0):
    """Positions on a straight line north, ``offset_east_m`` east of both waypoints."""
    return [np.array([offset_east_m, k * step_m, 1000.0]) for k in range(n)]


def test_passes_and_distances_match_the_sequencer():
    seq = WaypointSequencer(TRACK)
    level_north = rotation_global_to_body(0.0, 0.0, 0.0)
    rew = WaypointReward(TRACK, RewardConfig(progress_per_km=0.0, pass_bonus=1.0))
    passes, bonuses = [], []
    for t, p in enumerate(fly_north(150.0, n=45)):
        ev = seq.update(p, level_north, float(t))
        if ev is not None:
            passes.append(ev.min_distance_m)
        if t == 0:
            rew.start(p, seq.k)
            continue
        terms = rew.step(p, seq.k, ended=False)
        if terms.pass_distance_m is not None:
            bonuses.append((terms.pass_distance_m, terms.reward))
    assert len(passes) == 2
    assert [b[0] for b in bonuses] == passes  # the same minima, to the bit
    for d, r in bonuses:
        assert r == pytest.approx(1.0 - d / REACHED_M)


def test_progress_telescopes_to_the_distance_gained_in_km():
    rew = WaypointReward(TRACK, RewardConfig(pass_bonus=0.0))
    path = fly_north(0.0, n=10)  # 0 .. 900 m north: no pass yet
    rew.start(path[0], 0)
    total = sum(rew.step(p, 0, ended=False).reward for p in path[1:])
    assert total == pytest.approx((2000.0 - 1100.0) / 1000.0)


def test_crash_penalty_once_and_a_far_pass_earns_no_bonus():
    rew = WaypointReward(
        TRACK, RewardConfig(progress_per_km=0.0, pass_bonus=5.0, crash_penalty=7.0)
    )
    rew.start(np.array([1500.0, 1900.0, 1000.0]), 0)
    far = rew.step(np.array([1500.0, 2100.0, 1000.0]), 1, ended=False)  # 1.5 km abeam
    assert far.pass_distance_m > REACHED_M and far.reward == 0.0
    end = rew.step(np.array([1500.0, 2200.0, 1000.0]), 1, ended=True)
    assert end.reward == -7.0
    # a numerical crash has no position: no progress, still the penalty
    assert rew.step(np.full(3, np.nan), 1, ended=True).reward == -7.0


def test_departure_is_the_evaluation_band():
    alt = float(TRACK.waypoints_enu[:, 2].mean())
    assert departure(alt + DEPARTURE_ALT_BAND_M - 1.0, TRACK) is None
    assert "altitude band" in departure(alt - DEPARTURE_ALT_BAND_M - 1.0, TRACK)
    assert departure(math.nan, TRACK) is not None


def test_reward_config_rejects_bad_weights():
    with pytest.raises(ValueError, match="crash_penalty"):
        RewardConfig(crash_penalty=-1.0)
