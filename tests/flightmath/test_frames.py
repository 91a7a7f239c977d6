"""eq. 3 rotation and Euler-angle rates (SPEC.md section 2)."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from flightmath.frames import (
    YawUnwrapper,
    euler_rates_from_body_rates,
    heading_of,
    rotation_factors,
    rotation_global_to_body,
    unwrap_yaw,
    wrap_pi,
)

angles = st.tuples(
    st.floats(-math.pi, math.pi),
    st.floats(-math.pi / 2, math.pi / 2),
    st.floats(-math.pi, math.pi),
)


@given(angles)
def test_rotation_is_orthonormal_with_det_one(a):
    t = rotation_global_to_body(*a)
    np.testing.assert_allclose(t @ t.T, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(t), 1.0, abs_tol=1e-12)


@given(angles)
def test_closed_form_equals_the_product_of_eq3(a):
    t_phi, t_theta, t_psi, t0 = rotation_factors(*a)
    np.testing.assert_allclose(
        rotation_global_to_body(*a), t_phi @ t_theta @ t_psi @ t0, atol=1e-14
    )


@given(angles)
def test_matches_scipy_aerospace_sequence(a):
    roll, pitch, yaw = a
    # body -> NED is the intrinsic yaw-pitch-roll sequence; T0 takes ENU to NED.
    r_body_to_ned = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
    enu_to_ned = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
    np.testing.assert_allclose(
        rotation_global_to_body(*a), r_body_to_ned.T @ enu_to_ned, atol=1e-12
    )


def test_level_north_axes():
    t = rotation_global_to_body(0.0, 0.0, 0.0)
    np.testing.assert_allclose(t @ [0, 1, 0], [1, 0, 0])  # north is forward
    np.testing.assert_allclose(t @ [1, 0, 0], [0, 1, 0])  # east is the right wing
    np.testing.assert_allclose(t @ [0, 0, 1], [0, 0, -1])  # up is -z


def test_positive_pitch_raises_the_nose():
    t = rotation_global_to_body(0.0, math.radians(30), 0.0)
    up_body = t @ [0, 0, 1]
    assert up_body[0] > 0  # up is partly ahead: the nose points above the horizon


def test_positive_roll_lowers_the_right_wing():
    t = rotation_global_to_body(math.radians(30), 0.0, 0.0)
    right_wing_global = t.T @ [0, 1, 0]
    assert right_wing_global[2] < 0


def _simulate_euler(body_rates, roll0, pitch0, yaw0, dt_s=1e-4, n=2000):
    r = Rotation.from_euler("ZYX", [yaw0, pitch0, roll0])
    out = []
    for _ in range(n):
        yaw, pitch, roll = r.as_euler("ZYX")
        out.append((roll, pitch, yaw))
        r = r * Rotation.from_rotvec(np.asarray(body_rates) * dt_s)
    return np.array(out), dt_s


@given(
    st.tuples(st.floats(-1.0, 1.0), st.floats(-1.2, 1.2), st.floats(-3.0, 3.0)),
    st.tuples(st.floats(-1.0, 1.0), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)),
)
def test_euler_rates_match_finite_differences_of_simulated_angles(a, w):
    roll0, pitch0, yaw0 = a
    angles, dt = _simulate_euler(w, roll0, pitch0, yaw0, n=3)
    unwrapped = np.unwrap(angles, axis=0)
    fd = (unwrapped[2] - unwrapped[0]) / (2 * dt)
    roll, pitch, _ = angles[1]
    got = euler_rates_from_body_rates(roll, pitch, *w)
    np.testing.assert_allclose(got, fd, atol=2e-5 * (1 + np.abs(fd).max()))


def test_euler_rates_level_turn():
    # Level, 60 deg right bank, yaw rate 0.1 rad/s: p = 0, q = r_dot sin(phi), r = cos(phi).
    phi = math.radians(60)
    psi_dot = 0.1
    got = euler_rates_from_body_rates(
        phi, 0.0, 0.0, psi_dot * math.sin(phi), psi_dot * math.cos(phi)
    )
    np.testing.assert_allclose(got, [0.0, 0.0, psi_dot], atol=1e-12)


def test_euler_rates_finite_at_gimbal_lock():
    assert all(
        math.isfinite(v) for v in euler_rates_from_body_rates(0.1, math.pi / 2, 0.1, 0.2, 0.3)
    )


def test_wrap_and_unwrap():
    assert math.isclose(wrap_pi(3 * math.pi / 2), -math.pi / 2)
    yaw = np.array([3.0, 3.1, -3.1, -3.0])
    u = unwrap_yaw(yaw)
    assert np.all(np.diff(u) > 0)
    uw = YawUnwrapper()
    np.testing.assert_allclose([uw.update(v) for v in yaw], u)


def test_heading_of():
    assert math.isclose(heading_of(np.array([1.0, 0.0])), math.pi / 2)
    assert math.isclose(heading_of(np.array([0.0, 1.0])), 0.0)
