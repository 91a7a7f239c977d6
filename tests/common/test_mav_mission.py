"""Track <-> mission items <-> track, and missions as ArduPlane serves them (issue 9 item 2)."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from common.errors import LinkError
from common.mav import items_to_mission, mission_to_items
from common.trackfile import load_track
from flightmath.geo import GeoOrigin
from flightmath.mission import track_from_mission, track_to_mission
from flightmath.tracks import TrackError


@pytest.mark.parametrize("task", ["task1", "task2", "task3"])
def test_mission_round_trip(task):
    track, origin = load_track(f"configs/tracks/{task}.yaml")
    items = mission_to_items(track_to_mission(track, origin), 1, 1)
    assert items[0].seq == 0 and [it.seq for it in items] == list(range(len(items)))
    back, origin2 = track_from_mission(items_to_mission(items), leg_m=track.leg_m)
    assert back.closed == track.closed
    assert origin2 == origin
    # degE7 quantisation is about 1 cm
    assert np.max(np.abs(back.waypoints_enu - track.waypoints_enu)) < 0.02
    assert back.leg_m == track.leg_m
    assert back.start_heading_rad == pytest.approx(track.start_heading_rad, abs=1e-6)


@pytest.mark.parametrize(
    "task, leg_m", [("task1", 15000.0), ("task2", 15000.0), ("task3", 11000.0)]
)
def test_leg_length_comes_from_the_waypoints_not_home(task, leg_m):
    """d is the shortest leg between waypoints (task 3: 1.1 d; flights pass --leg-m), and
    it does not change when home (item 0) is far from the track, as on ArduPlane."""
    track, origin = load_track(f"configs/tracks/{task}.yaml")
    items = mission_to_items(track_to_mission(track, origin), 1, 1)
    assert track_from_mission(items_to_mission(items))[0].leg_m == pytest.approx(leg_m, abs=0.05)
    items[0].x += int(0.05 * 1e7)  # home 5.6 km north: the arming point, not the track start
    far, _ = track_from_mission(items_to_mission(items), frame_origin=origin)
    assert far.leg_m == pytest.approx(leg_m, abs=0.05)
    assert far.start_enu[1] == pytest.approx(0.05 * 1e7 * 0.011131884502145034, abs=0.01)
    np.testing.assert_allclose(far.waypoints_enu, track.waypoints_enu, atol=0.02)


def _item(seq, command, frame, lat=0.0, lon=0.0, alt=0.0, p1=0.0, p2=0.0):
    return M.MAVLink_mission_item_int_message(
        1, 1, seq, frame, command, 0, 1, p1, p2, 0, 0,
        int(round(lat * 1e7)), int(round(lon * 1e7)), alt, M.MAV_MISSION_TYPE_MISSION,
    )  # fmt: skip


HOME = (-35.3632621, 149.1652374, 584.0)  # SITL's CMAC: home 584 m MSL
WP = M.MAV_CMD_NAV_WAYPOINT
GLOBAL, REL, REL_INT = (
    M.MAV_FRAME_GLOBAL,
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
)


def _square(frame=REL_INT, alt=300.0, first_seq=1):
    d = 0.01  # about 1.1 km
    pts = [(HOME[0] + d, HOME[1]), (HOME[0] + d, HOME[1] + d), (HOME[0], HOME[1] + d)]
    return [_item(first_seq + k, WP, frame, la, lo, alt) for k, (la, lo) in enumerate(pts)]


def test_relative_altitudes_are_above_home():
    home = _item(0, WP, GLOBAL, *HOME)
    m = items_to_mission([home, *_square(REL_INT, 300.0)])
    assert m.home_alt_m == 584.0
    assert [w[2] for w in m.waypoints_lla] == [884.0] * 3
    for frame in (GLOBAL, M.MAV_FRAME_GLOBAL_INT):
        m = items_to_mission([home, *_square(frame, 1524.0)])
        assert [w[2] for w in m.waypoints_lla] == [1524.0] * 3
    m = items_to_mission([home, *_square(REL, 300.0)])
    assert [w[2] for w in m.waypoints_lla] == [884.0] * 3


@pytest.mark.parametrize(
    "frame", [M.MAV_FRAME_GLOBAL_TERRAIN_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT]
)
def test_terrain_frames_are_refused_by_name(frame):
    with pytest.raises(LinkError, match="TERRAIN.*not supported"):
        items_to_mission([_item(0, WP, GLOBAL, *HOME), *_square(frame, 100.0)])


def test_a_local_frame_waypoint_is_refused():
    with pytest.raises(LinkError, match="not a global frame"):
        items_to_mission([_item(0, WP, GLOBAL, *HOME), *_square(M.MAV_FRAME_LOCAL_NED, 100.0)])


def test_takeoff_and_other_items_are_skipped_with_a_log_line(caplog):
    items = [
        _item(0, WP, GLOBAL, *HOME),
        _item(1, M.MAV_CMD_NAV_TAKEOFF, REL_INT, 0, 0, 100.0, p1=15),
        _item(2, M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_FRAME_MISSION, p1=0, p2=25),
        *_square(REL_INT, 300.0, first_seq=3),
        _item(6, M.MAV_CMD_NAV_LOITER_UNLIM, REL_INT, HOME[0], HOME[1], 300.0),
    ]
    with caplog.at_level(logging.INFO, logger="common.mav"):
        m = items_to_mission(items)
    assert len(m.waypoints_lla) == 3 and not m.closed
    text = caplog.text
    assert "MAV_CMD_NAV_TAKEOFF" in text and "MAV_CMD_DO_CHANGE_SPEED" in text
    assert "MAV_CMD_NAV_LOITER_UNLIM" in text


def test_endless_jump_to_the_first_waypoint_after_a_takeoff_is_a_closed_track():
    items = [
        _item(0, WP, GLOBAL, *HOME),
        _item(1, M.MAV_CMD_NAV_TAKEOFF, REL_INT, 0, 0, 100.0),
        *_square(REL_INT, 300.0, first_seq=2),
        _item(5, M.MAV_CMD_DO_JUMP, M.MAV_FRAME_MISSION, p1=1, p2=-1),
    ]
    m = items_to_mission(items)
    assert m.closed and len(m.waypoints_lla) == 3


def test_jump_with_repeats_is_unrolled():
    """ArduPilot: DO_JUMP repeat 2 flies the loop three times, then goes on."""
    sq = _square(REL_INT, 300.0, first_seq=1)
    after = _item(5, WP, REL_INT, HOME[0] - 0.01, HOME[1], 300.0)
    items = [_item(0, WP, GLOBAL, *HOME), *sq, _item(4, M.MAV_CMD_DO_JUMP, 2, p1=2, p2=2), after]
    m = items_to_mission(items)
    assert not m.closed
    lats = [round(w[0], 4) for w in m.waypoints_lla]
    # wp1, then (wp2, wp3) three times, then the item after the jump
    assert len(lats) == 1 + 2 * 3 + 1
    np.testing.assert_allclose(
        [w[:2] for w in m.waypoints_lla[1:3]], [w[:2] for w in m.waypoints_lla[3:5]]
    )
    assert lats[-1] == round(HOME[0] - 0.01, 4)


def test_endless_jump_into_the_middle_is_unrolled_with_its_lead_in():
    sq = _square(REL_INT, 300.0, first_seq=1)
    items = [_item(0, WP, GLOBAL, *HOME), *sq, _item(4, M.MAV_CMD_DO_JUMP, 2, p1=2, p2=-1)]
    m = items_to_mission(items, unrolled_loops=5)
    assert not m.closed
    assert len(m.waypoints_lla) == 1 + 2 * 6  # the lead-in, then the loop 1 + 5 times


def test_jump_to_a_missing_item_is_an_error():
    items = [_item(0, WP, GLOBAL, *HOME), *_square(), _item(4, M.MAV_CMD_DO_JUMP, 2, p1=9, p2=-1)]
    with pytest.raises(LinkError, match="DO_JUMP to seq 9"):
        items_to_mission(items)


def test_single_waypoint_mission_needs_a_leg_length():
    items = [_item(0, WP, GLOBAL, *HOME), _square()[0]]
    with pytest.raises(TrackError, match="--leg-m"):
        track_from_mission(items_to_mission(items))
    track, _ = track_from_mission(items_to_mission(items), leg_m=600.0)
    assert track.leg_m == 600.0


def test_ekf_origin_frame_puts_the_track_where_local_position_ned_is():
    """With the EKF origin as the frame, a waypoint's local coordinates are exactly what
    LOCAL_POSITION_NED reports at that waypoint (both computed from the EKF origin)."""
    ekf = GeoOrigin(HOME[0] - 0.02, HOME[1] + 0.03)
    items = [_item(0, WP, GLOBAL, *HOME), *_square(GLOBAL, 1000.0)]
    track, origin = track_from_mission(items_to_mission(items), frame_origin=ekf)
    assert origin == ekf
    for wp, it in zip(track.waypoints_enu, items[1:], strict=True):
        np.testing.assert_allclose(wp, ekf.to_local(it.x / 1e7, it.y / 1e7, it.z), atol=1e-9)
