"""Frames and Euler angles (SPEC.md section 2).

Global frame: x east, y north, z up (metres). Body frame: x forward, y right
wing, z down. Angles in radians: roll phi in [-pi, pi], pitch theta in
[-pi/2, pi/2], yaw psi in [-pi, pi] measured from north towards east.
"""

from __future__ import annotations

import math

import numpy as np

#: T0 maps global (east, north, up) to (north, east, down) -- eq. 3.
T0 = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def rotation_global_to_body(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """T(phi, theta, psi) = T_phi T_theta T_psi T0 (eq. 3).

    Maps a vector in the global ENU frame into the body frame (x forward,
    y right wing, z down). The result is orthonormal with determinant +1.
    The product is written out in closed form (the columns of the NED->body
    direction-cosine matrix, permuted and signed by T0); ``rotation_factors``
    gives the four factors for checking.
    """
    return np.array(rotation_rows(roll_rad, pitch_rad, yaw_rad))


def rotation_rows(
    roll_rad: float, pitch_rad: float, yaw_rad: float
) -> tuple[tuple[float, ...], ...]:
    """``rotation_global_to_body`` as three rows of floats (the same values): what the
    per-frame code multiplies with, without numpy's small-array overhead (issue 18)."""
    cf, sf = math.cos(roll_rad), math.sin(roll_rad)
    ct, st = math.cos(pitch_rad), math.sin(pitch_rad)
    cp, sp = math.cos(yaw_rad), math.sin(yaw_rad)
    # Columns: body components of global east, north and up.
    return (
        (ct * sp, ct * cp, st),
        (sf * st * sp + cf * cp, sf * st * cp - cf * sp, -sf * ct),
        (cf * st * sp - sf * cp, cf * st * cp + sf * sp, -cf * ct),
    )


def rotation_factors(
    roll_rad: float, pitch_rad: float, yaw_rad: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(T_phi, T_theta, T_psi, T0) exactly as written in eq. 3."""
    cf, sf = math.cos(roll_rad), math.sin(roll_rad)
    ct, st = math.cos(pitch_rad), math.sin(pitch_rad)
    cp, sp = math.cos(yaw_rad), math.sin(yaw_rad)
    t_phi = np.array([[1.0, 0.0, 0.0], [0.0, cf, sf], [0.0, -sf, cf]])
    t_theta = np.array([[ct, 0.0, -st], [0.0, 1.0, 0.0], [st, 0.0, ct]])
    t_psi = np.array([[cp, sp, 0.0], [-sp, cp, 0.0], [0.0, 0.0, 1.0]])
    return t_phi, t_theta, t_psi, T0.copy()


def euler_rates_from_body_rates(
    roll_rad: float, pitch_rad: float, p_rad_s: float, q_rad_s: float, r_rad_s: float
) -> tuple[float, float, float]:
    """Euler-angle time derivatives from body rates p, q, r (SPEC.md section 2).

    phi_dot = p + (q sin(phi) + r cos(phi)) tan(theta)
    theta_dot = q cos(phi) - r sin(phi)
    psi_dot = (q sin(phi) + r cos(phi)) / cos(theta)

    Returns (roll_rate, pitch_rate, yaw_rate) in rad/s. Singular at
    theta = +-pi/2 (gimbal lock); cos(theta) is floored at 1e-6 there.
    """
    cf, sf = math.cos(roll_rad), math.sin(roll_rad)
    ct = math.cos(pitch_rad)
    if abs(ct) < 1e-6:
        ct = math.copysign(1e-6, ct if ct != 0.0 else 1.0)
    tt = math.sin(pitch_rad) / ct
    roll_rate = p_rad_s + (q_rad_s * sf + r_rad_s * cf) * tt
    pitch_rate = q_rad_s * cf - r_rad_s * sf
    yaw_rate = (q_rad_s * sf + r_rad_s * cf) / ct
    return roll_rate, pitch_rate, yaw_rate


def wrap_pi(angle_rad: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle (or array of angles) into [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def unwrap_yaw(yaw_rad: np.ndarray) -> np.ndarray:
    """Continuous yaw from samples wrapped to [-pi, pi] (removes +-2 pi jumps)."""
    return np.unwrap(np.asarray(yaw_rad, dtype=float))


def heading_of(vector_en: np.ndarray) -> float:
    """Heading (rad, from north towards east) of a horizontal (east, north) vector."""
    return math.atan2(float(vector_en[0]), float(vector_en[1]))


class YawUnwrapper:
    """Streaming ``unwrap_yaw``: each sample moves by the wrapped difference."""

    def __init__(self) -> None:
        self._last: float | None = None
        self._value = 0.0

    def update(self, yaw_rad: float) -> float:
        """The continuous yaw for this (wrapped) sample, rad."""
        if self._last is None:
            self._value = float(yaw_rad)
        else:
            self._value += float(wrap_pi(float(yaw_rad) - self._last))
        self._last = float(yaw_rad)
        return self._value
