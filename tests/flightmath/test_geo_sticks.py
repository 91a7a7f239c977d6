"""Flat-earth geo, stick <-> PWM, track <-> mission."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from flightmath.geo import GeoOrigin, enu_from_ned, ned_from_enu
from flightmath.mission import track_from_mission, track_to_mission
from flightmath.sticks import pwm_to_stick, pwm_to_throttle, stick_to_pwm, throttle_to_pwm
from flightmath.tracks import polygon_track, zigzag_track


@given(st.floats(-60e3, 60e3), st.floats(-60e3, 60e3), st.floats(0, 5000))
def test_geo_round_trip(e, n, u):
    o = GeoOrigin(59.0, 18.0)
    np.testing.assert_allclose(
        o.to_local(*o.to_geodetic(np.array([e, n, u]))), [e, n, u], atol=1e-6
    )


def test_geo_scale():
    o = GeoOrigin(0.0, 0.0)
    # One arc-minute of latitude at the equator is about 1843 m (WGS-84 meridional radius).
    assert abs(o.to_local(1 / 60, 0, 0)[1] - 1842.9) < 1.0


def test_enu_ned():
    np.testing.assert_array_equal(enu_from_ned(np.array([1.0, 2, 3])), [2, 1, -3])
    np.testing.assert_array_equal(ned_from_enu(enu_from_ned(np.array([1.0, 2, 3]))), [1, 2, 3])


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_stick_to_pwm_always_in_range(u):
    pwm = stick_to_pwm(u)
    assert isinstance(pwm, int) and 1000 <= pwm <= 2000


def test_stick_values():
    assert stick_to_pwm(0.0) == 1500 and stick_to_pwm(1.0) == 2000 and stick_to_pwm(-1.0) == 1000
    assert stick_to_pwm(math.nan) == 1500 and stick_to_pwm(5.0) == 2000
    assert stick_to_pwm(0.5, reversed_=True) == 1250
    assert pwm_to_stick(1750) == 0.5 and pwm_to_stick(900) == -1.0
    assert throttle_to_pwm(0.5) == 1500 and pwm_to_throttle(2000) == 1.0
    assert throttle_to_pwm(math.nan) == 1000


@pytest.mark.parametrize(
    "track",
    [
        polygon_track("t1", n_sides=5, leg_m=15000, turn_deg=72, alt_m=1524.0),
        zigzag_track("t3", n_waypoints=10, leg_m=10000, alpha_step_deg=3, growth=1.1, alt_m=1524),
    ],
)
def test_mission_round_trip_gives_identical_local_waypoints(track):
    o = GeoOrigin(59.0, 18.0)
    m = track_to_mission(track, o)
    # degE7 quantisation as on the wire
    m = type(m)(
        m.home_lat_deg,
        m.home_lon_deg,
        tuple((round(a * 1e7) / 1e7, round(b * 1e7) / 1e7, c) for a, b, c in m.waypoints_lla),
        m.closed,
    )
    back, o2 = track_from_mission(m)
    assert o2 == o and back.closed == track.closed
    np.testing.assert_allclose(back.waypoints_enu, track.waypoints_enu, atol=0.02)
    assert abs(back.leg_m - track.leg_m) < 0.02
