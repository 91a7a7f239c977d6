"""StatePipeline: telemetry samples -> frames (the path flight and training share)."""

import math

import numpy as np

from flightmath.features import build_state
from flightmath.frames import euler_rates_from_body_rates
from flightmath.pipeline import StatePipeline
from flightmath.tracks import polygon_track

TRACK = polygon_track("t1", n_sides=5, leg_m=15000, turn_deg=72, alt_m=1524.0)


def test_no_frame_before_position_or_for_non_finite_attitude():
    pipe = StatePipeline(TRACK)
    assert pipe.on_attitude(0.0, 0, 0, 0, 0, 0, 0) is None
    pipe.on_position(0.0, np.array([0, 0, 1524.0]), np.array([0, 200.0, 0]))
    assert pipe.on_attitude(0.0, math.nan, 0, 0, 0, 0, 0) is None
    assert pipe.on_attitude(0.0, 0, 0, 0, 0, 0, 0) is not None


def test_local_position_ned_and_attitude_ms_match_the_enu_form():
    a, b = StatePipeline(TRACK), StatePipeline(TRACK)
    a.on_local_position_ned(1200, 100.0, -20.0, -1500.0, 200.0, 5.0, -1.0)
    b.on_position(1.2, np.array([-20.0, 100.0, 1500.0]), np.array([5.0, 200.0, 1.0]))
    fa = a.on_attitude_ms(1200, 0.1, 0.05, 0.2, 0.01, 0.02, 0.03)
    fb = b.on_attitude(1.2, 0.1, 0.05, 0.2, 0.01, 0.02, 0.03)
    np.testing.assert_array_equal(fa.x, fb.x)
    np.testing.assert_array_equal(fa.position_enu, fb.position_enu)


def test_frame_equals_the_pure_functions():
    pipe = StatePipeline(TRACK)
    pos, vel = np.array([30.0, 500.0, 1530.0]), np.array([1.0, 220.0, 0.5])
    pipe.on_position(3.0, pos, vel)
    att = (0.3, 0.05, 0.1)
    pqr = (0.05, 0.02, 0.01)
    f = pipe.on_attitude(3.0, *att, *pqr)
    rates = euler_rates_from_body_rates(att[0], att[1], *pqr)
    want = build_state(
        roll_rad=att[0],
        pitch_rad=att[1],
        yaw_rad=att[2],
        euler_rates_rad_s=rates,
        position_enu=pos,
        wp_i_enu=TRACK.waypoint(0),
        wp_next_enu=TRACK.waypoint(1),
        leg_m=TRACK.leg_m,
    )
    np.testing.assert_allclose(f.x, want, atol=1e-6)
    assert f.position_age_s == 0.0 and f.waypoint_k == 0 and f.passed is None


def test_fly_a_lap_passes_each_waypoint_once_in_order():
    """A kinematic aircraft flying the pentagon's legs gets one pass per waypoint."""
    pipe = StatePipeline(TRACK)
    pts = np.vstack([TRACK.start_enu, TRACK.waypoints_enu, TRACK.waypoints_enu[:1]])
    t, passes, yaws = 0.0, [], []
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        heading = math.atan2(*(b - a)[:2])
        vel = (b - a) / 60.0  # 250 m/s: each 15 km leg takes 600 samples of 0.1 s
        for s in np.linspace(0, 1, 600, endpoint=False):
            pipe.on_position(t, a + s * (b - a) + np.array([5.0, 0, 0]), vel)
            f = pipe.on_attitude(t, 0.0, 0.0, heading, 0, 0, 0)
            yaws.append(f.yaw_unwrapped_rad)
            if f.passed:
                passes.append(f.passed)
            t += 0.1
    assert [p.waypoint_index for p in passes] == [0, 1, 2, 3, 4]
    assert all(p.min_distance_m < 30 for p in passes)
    assert np.all(np.abs(np.diff(yaws)) < math.pi)  # continuous across +-pi


def test_repeated_or_older_attitude_gives_no_frame():
    pipe = StatePipeline(TRACK)
    pipe.on_position(0.0, np.array([0, 0, 1524.0]), np.array([0, 200.0, 0]))
    assert pipe.on_attitude(0.0, 0, 0, 0, 0, 0, 0) is not None
    assert pipe.on_attitude(0.0, 0, 0, 0, 0, 0, 0) is None  # lockstep's held frame 0
    pipe.on_position(0.1, np.array([0, 20, 1524.0]), np.array([0, 200.0, 0]))
    assert pipe.on_attitude(0.1, 0, 0, 0, 0, 0, 0) is not None
    assert pipe.on_attitude(0.05, 0, 0, 0, 0, 0, 0) is None


def test_local_position_is_shifted_by_the_ekf_origin():
    """ArduPilot reports LOCAL_POSITION_NED from its EKF origin: the pipeline adds where
    that origin lies in the track frame, so the state is the same as with home-relative
    positions."""
    from flightmath.geo import GeoOrigin, local_origin_offset

    track_origin = GeoOrigin(59.0, 18.0)
    offset = local_origin_offset(track_origin, 59.01, 18.02, 35.0)  # EKF origin elsewhere
    assert offset[0] > 1000 and offset[1] > 1000 and offset[2] == 35.0
    plain, shifted = StatePipeline(TRACK), StatePipeline(TRACK, ned_origin_enu_m=offset)
    p_enu = np.array([120.0, 2500.0, 1524.0])
    rel = p_enu - offset  # what the vehicle reports relative to its EKF origin
    plain.on_local_position_ned(0, p_enu[1], p_enu[0], -p_enu[2], 250.0, 0.0, 0.0)
    shifted.on_local_position_ned(0, rel[1], rel[0], -rel[2], 250.0, 0.0, 0.0)
    a = plain.on_attitude_ms(0, 0.1, 0.02, 0.05, 0.0, 0.0, 0.0)
    b = shifted.on_attitude_ms(0, 0.1, 0.02, 0.05, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    np.testing.assert_allclose(a.position_enu, b.position_enu, atol=1e-6)
