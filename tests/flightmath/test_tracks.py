"""The paper's three task tracks (SPEC.md section 3): leg lengths, turn angles, mirror."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from common.errors import ConfigError
from common.trackfile import load_track
from flightmath.tracks import TrackError, polygon_track, zigzag_track


def test_task1_clockwise_pentagon():
    t, origin = load_track("configs/tracks/task1.yaml")
    assert t.closed and t.n_waypoints == 5 and t.leg_m == 15000.0
    np.testing.assert_allclose(t.leg_lengths_m(), 15000.0, atol=1e-6)
    # the start is a vertex: start -> w1 plus five lap legs, all 15 km, all right turns of 72 deg
    np.testing.assert_allclose(t.turn_angles_deg(), 72.0, atol=1e-9)
    np.testing.assert_allclose(t.waypoints_enu[:, 2], 1524.0)
    assert t.start_heading_rad == pytest.approx(0.0)  # heading north for the first waypoint
    np.testing.assert_allclose(t.waypoints_enu[-1], t.start_enu, atol=1e-9)  # lap closes at start
    assert (origin.lat_deg, origin.lon_deg) == (59.0, 18.0)


def test_task2_is_task1_mirrored_about_the_y_axis():
    t1, _ = load_track("configs/tracks/task1.yaml")
    t2, _ = load_track("configs/tracks/task2.yaml")
    np.testing.assert_allclose(t2.waypoints_enu, t1.waypoints_enu * [-1, 1, 1], atol=1e-9)
    np.testing.assert_allclose(t2.turn_angles_deg(), -72.0, atol=1e-9)  # first turn to the left
    np.testing.assert_allclose(t2.leg_lengths_m(), 15000.0, atol=1e-6)
    assert t2.closed


def test_task3_zigzag_from_the_papers_recurrence():
    t, _ = load_track("configs/tracks/task3.yaml")
    assert not t.closed and t.n_waypoints == 10 and t.leg_m == 10000.0
    legs = t.leg_lengths_m()
    np.testing.assert_allclose(legs, [10000.0 * 1.1**j for j in range(10)], rtol=1e-12)
    # alpha_j = 3, -6, 9, ..., -30 deg: the heading of leg j
    pts = np.vstack([t.start_enu, t.waypoints_enu])
    d = np.diff(pts[:, :2], axis=0)
    headings = np.degrees(np.arctan2(d[:, 0], d[:, 1]))
    np.testing.assert_allclose(headings, [(-1) ** j * 3 * (j + 1) for j in range(10)], atol=1e-9)
    # the turns needed: about 9, 15, 21, ... deg, alternating sides
    turns = t.turn_angles_deg()
    np.testing.assert_allclose(np.abs(turns), [6 * j + 3 for j in range(1, 10)], atol=1e-9)
    assert np.all(np.sign(turns[:-1]) == -np.sign(turns[1:]))


@given(
    n=st.integers(3, 12),
    leg=st.floats(100.0, 50000.0),
    hdg=st.floats(-180.0, 180.0),
    cw=st.booleans(),
)
def test_any_regular_polygon_closes_with_equal_legs_and_turns(n, leg, hdg, cw):
    t = polygon_track("p", n_sides=n, leg_m=leg, turn_deg=360.0 / n, alt_m=1000.0,
                      start_heading_deg=hdg, clockwise=cw)  # fmt: skip
    np.testing.assert_allclose(t.leg_lengths_m(), leg, rtol=1e-9)
    np.testing.assert_allclose(t.turn_angles_deg(), (1 if cw else -1) * 360.0 / n, atol=1e-6)
    m = t.mirrored()
    np.testing.assert_allclose(m.mirrored().waypoints_enu, t.waypoints_enu)
    np.testing.assert_allclose(m.turn_angles_deg(), -t.turn_angles_deg(), atol=1e-6)
    diff = (math.degrees(t.start_heading_rad) - hdg + 180.0) % 360.0 - 180.0
    assert abs(diff) < 1e-6


def test_impossible_tracks_fail_clearly(tmp_path):
    with pytest.raises(TrackError, match="do not close"):
        polygon_track("bad", n_sides=5, leg_m=1.0, turn_deg=70.0, alt_m=1.0)
    with pytest.raises(TrackError, match="n_waypoints"):
        zigzag_track("bad", n_waypoints=0, leg_m=1.0, alpha_step_deg=3, growth=1.1, alt_m=1)
    p = tmp_path / "t.yaml"
    p.write_text("name: x\ngenerator: polygon\n")
    with pytest.raises(ConfigError, match="polygon"):
        load_track(p)
    p.write_text(
        "name: x\ngenerator: polygon\npolygon: {n_sides: 5, leg_m: 1, turn_deg: 70, alt_m: 1}\n"
    )
    with pytest.raises(ConfigError, match=str(p)):
        load_track(p)
