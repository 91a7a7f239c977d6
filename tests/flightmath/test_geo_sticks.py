"""Flat-earth geo, stick <-> PWM, track <-> mission."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from common import mav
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
    # ArduPilot's sphere: 0.011131884502145034 m per 1e-7 deg, so 1/60 deg is 1855.3 m
    # (WGS-84's meridional radius would give 1842.9 m).
    assert abs(o.to_local(1 / 60, 0, 0)[1] - 1855.31) < 0.01


def _ardupilot_ne_m(lat0_e7: int, lon0_e7: int, lat_e7: int, lon_e7: int) -> tuple[float, float]:
    """Location::get_distance_NE from the origin, on degE7 integers as ArduPilot stores them
    (libraries/AP_Common/Location.cpp), written out independently of flightmath.geo."""
    scale = max(math.cos((lat_e7 + lat0_e7) / 2 * 1e-7 * math.pi / 180), 0.01)
    return (lat_e7 - lat0_e7) * 0.011131884502145034, (
        lon_e7 - lon0_e7
    ) * 0.011131884502145034 * scale


@pytest.mark.parametrize("lat0", [-35.363262, 0.0, 47.4, 64.8])
@pytest.mark.parametrize("bearing_deg", [0.0, 45.0, 90.0, 200.0, 315.0])
def test_geo_matches_ardupilot_at_20km(lat0, bearing_deg):
    """Issue 9 item 1: a track point 20 km out, sent as a degE7 mission item, and the
    position ArduPilot would report there (LOCAL_POSITION_NED from the EKF origin) agree
    to well under 1 m."""
    o = GeoOrigin(lat0, 149.165237)
    b = math.radians(bearing_deg)
    enu = np.array([20e3 * math.sin(b), 20e3 * math.cos(b), 1524.0])
    lat, lon, _ = o.to_geodetic(enu)
    lat_e7, lon_e7 = int(round(lat * 1e7)), int(round(lon * 1e7))
    n_ap, e_ap = _ardupilot_ne_m(
        int(round(lat0 * 1e7)), int(round(o.lon_deg * 1e7)), lat_e7, lon_e7
    )
    back = o.to_local(lat_e7 / 1e7, lon_e7 / 1e7, 1524.0)
    assert abs(back[0] - e_ap) < 0.05 and abs(back[1] - n_ap) < 0.05
    assert np.linalg.norm(back[:2] - enu[:2]) < 0.05


def test_geo_track_and_bridge_position_agree_at_20km():
    """The companion's track (from the mission's degE7 items) and the bridge's
    LOCAL_POSITION_NED for a vehicle standing on that waypoint agree to < 1 m."""
    from sim_bridge.telemetry import local_position_ned

    o = GeoOrigin(-35.363262, 149.165237)
    track = polygon_track("p20", n_sides=5, leg_m=20e3, turn_deg=72, alt_m=1524.0)
    mission = track_to_mission(track, o)
    items = mav.mission_to_items(mission, 1, 1)
    back, origin = track_from_mission(mav.items_to_mission(items))
    for wp_enu, it in zip(back.waypoints_enu, items[1:-1], strict=True):  # last: DO_JUMP
        state = _state_at(origin, it.x / 1e7, it.y / 1e7, it.z)
        msg = local_position_ned(state, 0)
        pos_enu = np.array([msg.y, msg.x, -msg.z])
        assert np.linalg.norm(pos_enu - wp_enu) < 1.0


def _state_at(origin, lat, lon, alt):
    from sim_bridge.vehicle import VehicleState

    fields = {f: 0.0 for f in VehicleState.__dataclass_fields__}
    fields.update(
        lat_deg=lat,
        lon_deg=lon,
        alt_m=alt,
        enu_m=origin.to_local(lat, lon, alt),
        vel_enu_m_s=np.zeros(3),
    )
    return VehicleState(**fields)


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
    back, o2 = track_from_mission(m, leg_m=track.leg_m)
    assert o2 == o and back.closed == track.closed
    np.testing.assert_allclose(back.waypoints_enu, track.waypoints_enu, atol=0.02)
    assert back.leg_m == track.leg_m
