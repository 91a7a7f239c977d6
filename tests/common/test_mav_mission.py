"""Track <-> mission items <-> track: identical waypoints in the local frame."""

from __future__ import annotations

import numpy as np
import pytest

from common.mav import items_to_mission, mission_to_items
from common.trackfile import load_track
from flightmath.mission import track_from_mission, track_to_mission


@pytest.mark.parametrize("task", ["task1", "task2", "task3"])
def test_mission_round_trip(task):
    track, origin = load_track(f"configs/tracks/{task}.yaml")
    items = mission_to_items(track_to_mission(track, origin), 1, 1)
    assert items[0].seq == 0 and [it.seq for it in items] == list(range(len(items)))
    back, origin2 = track_from_mission(items_to_mission(items))
    assert back.closed == track.closed
    assert origin2 == origin
    # degE7 quantisation is about 1 cm
    assert np.max(np.abs(back.waypoints_enu - track.waypoints_enu)) < 0.02
    assert back.leg_m == pytest.approx(track.leg_m, abs=0.02)
    assert back.start_heading_rad == pytest.approx(track.start_heading_rad, abs=1e-6)
