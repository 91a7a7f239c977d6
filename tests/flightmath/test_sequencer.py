"""flightmath.sequencer: the current waypoint advances once per real passage (SPEC.md section 2)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flightmath.features import waypoint_vector_body
from flightmath.frames import rotation_global_to_body
from flightmath.sequencer import WaypointSequencer, finish_line_fraction
from flightmath.tracks import Track, polygon_track

ALT = 1524.0
PENTAGON = polygon_track("t1", n_sides=5, leg_m=15000, turn_deg=72, alt_m=ALT)


def naive_eq10_passes(track, positions, headings):
    """The old rule as a reference: advance whenever waypoint i is behind the body x-axis."""
    k = 0
    for p, h in zip(positions, headings, strict=True):
        t = rotation_global_to_body(0, 0, h)
        if waypoint_vector_body(track.waypoint(k), p, t)[0] <= 0:
            k += 1
    return k


def fly(seq, positions, headings, dt_s=0.1):
    events = []
    for i, (p, h) in enumerate(zip(positions, headings, strict=True)):
        ev = seq.update(p, rotation_global_to_body(0, 0, h), t_s=i * dt_s)
        if ev:
            events.append((i, ev))
    return events


def straight(start, heading, n, step_m=25.0):
    d = np.array([math.sin(heading), math.cos(heading), 0.0])
    return [np.asarray(start, float) + i * step_m * d for i in range(n)], [heading] * n


def test_sequencer_advances_when_waypoint_falls_behind_and_keeps_minimum():
    track = Track("line", np.array([[100.0, 1000, ALT], [0, 2000, ALT]]), closed=False, leg_m=1000)
    seq = WaypointSequencer(track)
    pos, hdg = straight([0, 0, ALT], 0.0, 43, step_m=50.0)
    events = [ev for _, ev in fly(seq, pos, hdg)]
    assert [e.k for e in events] == [0, 1]
    assert [e.how for e in events] == ["reached", "reached"]
    assert math.isclose(events[0].min_distance_m, 100.0)  # abeam at y = 1000
    assert math.isclose(events[1].min_distance_m, 0.0)
    t = rotation_global_to_body(0, 0, 0)
    assert seq.finished and seq.update(np.array([0, 3000, ALT]), t, 10.0) is None


def test_closed_track_wraps_and_counts_laps():
    seq = WaypointSequencer(PENTAGON)
    for k in range(12):
        wp = seq.current()
        prev = PENTAGON.waypoint(k - 1) if k else PENTAGON.start_enu
        heading = math.atan2(*(wp - prev)[:2])
        along = (wp - prev) / np.linalg.norm(wp - prev)
        t = rotation_global_to_body(0, 0, heading)
        assert seq.update(wp - 50.0 * along, t, 2 * k) is None  # approaching, ahead
        ev = seq.update(wp + 1.0 * along, t, 2 * k + 1)  # just past, looking along the leg
        assert ev is not None and ev.k == k and ev.waypoint_index == k % 5
    assert seq.laps == 2 and not seq.finished
    np.testing.assert_allclose(seq.current(), PENTAGON.waypoints_enu[2])


def test_turning_away_from_the_track_never_advances():
    """Fly towards waypoint 0, turn back 5 km short and fly 60 km away: the old rule
    passes every waypoint of nine laps; no waypoint has been passed."""
    start = PENTAGON.start_enu
    h0 = PENTAGON.start_heading_rad
    p1, h1 = straight(start, h0, 400)  # 10 km along the first leg (15 km long)
    p2, h2 = straight(p1[-1], h0 + math.radians(150), 2400)  # 60 km away
    pos, hdg = p1 + p2, h1 + h2
    assert naive_eq10_passes(PENTAGON, pos, hdg) >= 45  # the cascade this fixes
    seq = WaypointSequencer(PENTAGON)
    assert fly(seq, pos, hdg) == []
    assert seq.k == 0


def test_far_pass_counts_once_by_the_finish_line_and_keeps_its_distance():
    """3 km abeam of waypoint 0, parallel to the leg: passed once ("crossed"), with the
    3 km minimum (evaluation calls it a miss); waypoint 1 is not passed on the way out."""
    h0 = PENTAGON.start_heading_rad
    east_of_track = np.array([math.cos(h0), -math.sin(h0), 0.0]) * 3000.0
    pos, hdg = straight(PENTAGON.start_enu + east_of_track, h0, 1400)  # 35 km
    seq = WaypointSequencer(PENTAGON)
    events = fly(seq, pos, hdg)
    assert len(events) == 1
    i, ev = events[0]
    assert ev.k == 0 and ev.how == "crossed"
    assert ev.min_distance_m == pytest.approx(3000.0, abs=30.0)
    assert i == pytest.approx(15000 / 25.0, abs=2)  # at the line through w0
    assert naive_eq10_passes(PENTAGON, pos, hdg) >= 2


def test_a_crossing_is_a_change_of_side():
    """Starting beyond the next waypoint's finish line does not count as crossing it."""
    seq = WaypointSequencer(PENTAGON)
    a, b = PENTAGON.start_enu, PENTAGON.waypoint(0)
    beyond = b + 2.0 * (b - a)  # far past w0's line, 30 km from w0
    back = rotation_global_to_body(0, 0, PENTAGON.start_heading_rad + math.pi)
    assert finish_line_fraction(beyond, a, b) > 1
    for i in range(20):
        assert seq.update(beyond, back, i * 0.1) is None
    assert seq.k == 0


def test_reach_radius_is_checked():
    with pytest.raises(ValueError, match="reach_radius_m"):
        WaypointSequencer(PENTAGON, reach_radius_m=0.0)


@settings(max_examples=60, deadline=None)
@given(
    turns=st.lists(st.floats(-0.2, 0.2), min_size=50, max_size=50),
    seg=st.integers(20, 120),
)
def test_random_flights_never_advance_twice_without_a_passage(turns, seg):
    """Random wandering flights (heading rate changes every ``seg`` frames): between two
    advances the aircraft came within the radius of the waypoint or crossed its line."""
    seq = WaypointSequencer(PENTAGON, reach_radius_m=1000.0)
    p, h = PENTAGON.start_enu.astype(float).copy(), PENTAGON.start_heading_rad
    prev_frac = None
    near = False
    for i in range(50 * seg):
        h += turns[i // seg] * 0.1
        p = p + 25.0 * np.array([math.sin(h), math.cos(h), 0.0])
        wp, a = seq.current(), seq.inbound_start()
        near = near or float(np.linalg.norm(wp - p)) <= 1000.0
        frac = finish_line_fraction(p, a, wp)
        crossed = prev_frac is not None and prev_frac < 1.0 <= frac
        ev = seq.update(p, rotation_global_to_body(0, 0, h), i * 0.1)
        prev_frac = frac
        if ev is not None:
            assert near or crossed, f"advanced at frame {i} without a passage"
            near, prev_frac = False, None


def test_a_frame_rolled_past_the_bank_limit_does_not_reach():
    """Issue 21: a steep roll puts a waypoint 967 m away behind the nose; that frame is not
    a pass, and the same geometry back inside the bank limit is."""
    seq = WaypointSequencer(PENTAGON)
    wp = PENTAGON.waypoint(0)
    h0 = PENTAGON.start_heading_rad
    t = rotation_global_to_body(0, 0, h0)
    side = np.array([math.cos(h0), -math.sin(h0), 0.0])
    along = np.array([math.sin(h0), math.cos(h0), 0.0])
    assert seq.update(wp - 5000 * along + 967 * side, t, 0.0, bank_rad=0.0) is None
    near = wp - 10 * along + 967 * side  # short of the finish line, 967 m away
    away = rotation_global_to_body(0, 0, h0 + math.radians(120))  # the nose swung past it
    for bank in (math.radians(95), math.radians(-120)):
        assert seq.update(near, away, 0.1, bank_rad=bank) is None
    ev = seq.update(near, away, 0.2, bank_rad=math.radians(85))
    assert ev is not None and ev.how == "reached" and ev.min_distance_m == pytest.approx(967, abs=1)
    with pytest.raises(ValueError, match="reach_max_bank_deg"):
        WaypointSequencer(PENTAGON, reach_max_bank_deg=0.0)


def test_a_start_beside_the_finish_line_is_not_a_crossing_without_an_approach():
    """Issue 21: a run that starts just short of waypoint 0's line, 2.8 km to the side,
    crossed it at 2.8 km on its first frames; now it must come 500 m nearer first."""
    a, b = PENTAGON.start_enu, PENTAGON.waypoint(0)
    h0 = PENTAGON.start_heading_rad
    side = np.array([math.cos(h0), -math.sin(h0), 0.0]) * 2800.0
    along = (b - a) / np.linalg.norm(b - a)
    pos, hdg = straight(b - 100 * along + side, h0, 40)  # 1 km along, parallel
    assert finish_line_fraction(pos[0], a, b) < 1 < finish_line_fraction(pos[-1], a, b)
    seq = WaypointSequencer(PENTAGON)
    assert fly(seq, pos, hdg) == []
    loose = WaypointSequencer(PENTAGON, approach_m=0.0)  # the old rule
    ((_, ev),) = fly(loose, pos, hdg)
    assert ev.how == "crossed" and ev.min_distance_m == pytest.approx(2800, abs=5)
