"""The 12-D state (eq. 7-11), eq. 10 and mirroring (SPEC.md sections 2, 4)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from flightmath.features import (
    FEATURE_NAMES,
    FEATURE_UNITS,
    FEATURE_VERSION,
    N_FEATURES,
    build_state,
    feature_spec,
    feature_spec_mismatch,
    mirror_action,
    mirror_state,
    nearest_ahead_index,
    waypoint_vector_body,
)
from flightmath.frames import euler_rates_from_body_rates, rotation_global_to_body
from flightmath.tracks import Track, polygon_track

ALT = 1524.0


def state_at(roll, pitch, yaw, wp, pos=(0.0, 0.0, ALT), nxt=None, leg=15000.0, rates=(0, 0, 0)):
    return build_state(
        roll_rad=roll,
        pitch_rad=pitch,
        yaw_rad=yaw,
        euler_rates_rad_s=rates,
        position_enu=np.array(pos),
        wp_i_enu=np.array(wp),
        wp_next_enu=np.array(nxt if nxt is not None else wp),
        leg_m=leg,
    )


def test_level_north_waypoint_dead_ahead():
    x = state_at(0, 0, 0, (0, 5000, ALT))
    np.testing.assert_allclose(x[5:8], [1, 0, 0], atol=1e-12)
    assert math.isclose(x[11], 5000 / 15000)
    np.testing.assert_allclose(x[:5], 0)


def test_level_north_waypoint_due_east():
    x = state_at(0, 0, 0, (5000, 0, ALT))
    np.testing.assert_allclose(x[5:8], [0, 1, 0], atol=1e-12)


def test_waypoint_above_is_minus_z():
    x = state_at(0, 0, 0, (0, 0, ALT + 100))
    np.testing.assert_allclose(x[5:8], [0, 0, -1], atol=1e-12)


def test_ninety_degree_right_roll():
    # Right wing down: east (was the right wing) is now "up" in the body frame (-z),
    # and global up is to the left (-y).
    x = state_at(math.pi / 2, 0, 0, (5000, 0, ALT), nxt=(0, 0, ALT + 10))
    np.testing.assert_allclose(x[5:8], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(x[8:11], [0, -1, 0], atol=1e-12)
    assert math.isclose(x[1], 0.25)


def test_180_degree_yaw():
    x = state_at(0, 0, math.pi, (0, 5000, ALT), nxt=(5000, 0, ALT))
    np.testing.assert_allclose(x[5:8], [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(x[8:11], [0, -1, 0], atol=1e-12)


def test_pitch_and_roll_normalisation():
    x = state_at(-math.pi, math.pi / 2 - 1e-9, 0, (0, 5000, ALT))
    assert math.isclose(x[0], 0.5, abs_tol=1e-8)
    assert math.isclose(x[1], -0.5)


def test_feature_spec_exports_names_units_version():
    spec = feature_spec()
    assert spec["version"] == FEATURE_VERSION
    assert len(spec["names"]) == len(FEATURE_UNITS) == N_FEATURES == len(FEATURE_NAMES) == 12
    assert feature_spec_mismatch(spec) is None
    bad = dict(spec, names=spec["names"][::-1])
    msg = feature_spec_mismatch(bad)
    assert "names" in msg and "pitch_n" in msg
    assert "version" in feature_spec_mismatch(dict(spec, version="other"))


# ---- mirroring -------------------------------------------------------------

vec12 = st.lists(st.floats(-1e3, 1e3), min_size=12, max_size=12).map(np.array)
vec3 = st.lists(st.floats(-1, 1), min_size=3, max_size=3).map(np.array)


@given(vec12, vec3)
def test_mirror_is_an_involution(x, u):
    np.testing.assert_array_equal(mirror_state(mirror_state(x)), x)
    np.testing.assert_array_equal(mirror_action(mirror_action(u)), u)


def test_mirror_signs():
    x = np.arange(1.0, 13.0)
    want = [1, -2, -3, 4, -5, 6, -7, 8, 9, -10, 11, 12]
    np.testing.assert_array_equal(mirror_state(x), want)
    np.testing.assert_array_equal(mirror_action(np.array([0.3, 0.4, 0.5])), [-0.3, 0.4, -0.5])


flight = st.fixed_dictionaries(
    {
        "roll": st.floats(-math.pi + 1e-3, math.pi - 1e-3),
        "pitch": st.floats(-1.4, 1.4),
        "yaw": st.floats(-math.pi + 1e-3, math.pi - 1e-3),
        "pqr": st.tuples(*[st.floats(-2, 2)] * 3),
        "pos": st.tuples(st.floats(-2e4, 2e4), st.floats(-2e4, 2e4), st.floats(500, 3000)),
        "lap_k": st.integers(0, 9),
    }
)


@given(flight)
def test_mirrored_flight_on_mirrored_track_gives_mirrored_features(f):
    """Flying the mirror image of a trajectory on the mirrored track (task 2 from
    task 1) yields exactly the mirrored state (SPEC.md section 4)."""
    track = polygon_track("t1", n_sides=5, leg_m=15000, turn_deg=72, alt_m=ALT)
    mirrored = track.mirrored()
    p, q, r = f["pqr"]

    def features(tr, roll, yaw, p_, r_, pos):
        rates = euler_rates_from_body_rates(roll, f["pitch"], p_, q, r_)
        return build_state(
            roll_rad=roll,
            pitch_rad=f["pitch"],
            yaw_rad=yaw,
            euler_rates_rad_s=rates,
            position_enu=np.array(pos),
            wp_i_enu=tr.waypoint(f["lap_k"]),
            wp_next_enu=tr.waypoint(f["lap_k"] + 1),
            leg_m=tr.leg_m,
        )

    x = features(track, f["roll"], f["yaw"], p, r, f["pos"])
    mpos = (-f["pos"][0], f["pos"][1], f["pos"][2])
    xm = features(mirrored, -f["roll"], -f["yaw"], -p, -r, mpos)
    np.testing.assert_allclose(xm, mirror_state(x), atol=1e-9)


# ---- waypoint index ----------------------------------------------------------


def test_waypoint_vector_body_is_eq8():
    t = rotation_global_to_body(0.1, 0.2, 0.3)
    w, p = np.array([100.0, 200, 300]), np.array([1.0, 2, 3])
    np.testing.assert_allclose(waypoint_vector_body(w, p, t), t @ (w - p))


def test_nearest_ahead_index_eq10():
    wps = np.array([[0, 1000, ALT], [0, -50, ALT], [0, 3000, ALT]], dtype=float)
    t = rotation_global_to_body(0, 0, 0)
    assert nearest_ahead_index(wps, np.array([0, 0, ALT]), t) == 0  # the closer one is behind
    t_south = rotation_global_to_body(0, 0, math.pi)
    assert nearest_ahead_index(wps, np.array([0, 0, ALT]), t_south) == 1
    assert nearest_ahead_index(wps, np.array([0, 5000, ALT]), t) is None


@pytest.mark.parametrize("leg", [0.0, -1.0, float("nan")])
def test_track_rejects_bad_leg(leg):
    with pytest.raises(ValueError, match="leg_m"):
        Track("x", np.zeros((1, 3)), closed=False, leg_m=leg)


def test_the_state_with_the_previous_stick():
    from flightmath.features import (
        FEATURE_VERSION_PREVIOUS_STICK,
        feature_spec,
        n_inputs,
        uses_previous_stick,
        with_previous_stick,
    )

    wide = feature_spec(True)
    assert wide["version"] == FEATURE_VERSION_PREVIOUS_STICK and len(wide["names"]) == 15
    assert wide["names"][12:] == ["prev_aileron", "prev_elevator", "prev_rudder"]
    assert n_inputs(wide) == 15 and n_inputs(feature_spec()) == 12
    assert uses_previous_stick(wide) and not uses_previous_stick(feature_spec())
    # both specs are this runtime's; an edited one of either kind is not
    assert feature_spec_mismatch(wide) is None and feature_spec_mismatch(feature_spec()) is None
    assert "names" in feature_spec_mismatch({**wide, "names": wide["names"][:12]})
    x = np.arange(12.0) + 1
    xu = with_previous_stick(x, [0.1, -0.2, 0.3])
    assert xu.shape == (15,) and np.array_equal(xu[:12], x)
    batch = with_previous_stick(np.ones((4, 12)), np.zeros((4, 3)))
    assert batch.shape == (4, 15)
    # the mirrored twin mirrors the stick as an action, and is an involution
    m = mirror_state(xu)
    np.testing.assert_array_equal(m[:12], mirror_state(x))
    np.testing.assert_array_equal(m[12:], mirror_action([0.1, -0.2, 0.3]))
    np.testing.assert_array_equal(mirror_state(m), xu)
