"""What the synthetic pilot reads off the state x_t (eq. 11), pure functions.

The expert decides from the same 12 numbers the behaviour-cloned policy sees,
so that what it does can be learnt from them (SPEC.md sections 2 and 4):
roll and pitch, their rates, and the body-frame unit vectors to waypoints i
and i+1 with the distance to i. A pilot looking out of the canopy sees the
waypoint marker at some bearing and elevation relative to the horizon; here
that is the body-frame unit vector rotated back through roll and pitch
(the inverse of T_phi T_theta in eq. 3), which leaves it in the heading frame
(x forward along the heading on the horizon, y right, z down).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightmath.features import FEATURE_NAMES

_IDX = {name: i for i, name in enumerate(FEATURE_NAMES)}


@dataclass(frozen=True)
class Perceived:
    """The quantities of x_t a pilot uses (angles in rad, rates in rad/s)."""

    roll_rad: float
    pitch_rad: float
    roll_rate_rad_s: float
    pitch_rate_rad_s: float
    yaw_rate_rad_s: float
    bearing_i_rad: float
    """Bearing of waypoint i from the heading, positive to the right."""
    elevation_i_rad: float
    """Elevation of waypoint i above the horizon."""
    bearing_next_rad: float
    """Bearing of waypoint i+1 from the heading, positive to the right."""
    elevation_next_rad: float
    """Elevation of waypoint i+1 above the horizon."""
    dist_i_n: float
    """||Delta'_i|| / d (eq. 11)."""


def heading_frame(v_body: np.ndarray, roll_rad: float, pitch_rad: float) -> np.ndarray:
    """Body-frame vector -> heading frame: (T_phi T_theta)^T v (eq. 3 without T_psi T0)."""
    cf, sf = math.cos(roll_rad), math.sin(roll_rad)
    ct, st = math.cos(pitch_rad), math.sin(pitch_rad)
    x, y, z = (float(c) for c in v_body)
    y, z = cf * y - sf * z, sf * y + cf * z  # T_phi^T
    x, z = ct * x + st * z, -st * x + ct * z  # T_theta^T
    return np.array([x, y, z])


def bearing_elevation(v_body: np.ndarray, roll_rad: float, pitch_rad: float) -> tuple[float, float]:
    """(bearing right of the heading, elevation above the horizon) of a body-frame vector, rad."""
    x, y, z = heading_frame(v_body, roll_rad, pitch_rad)
    return math.atan2(y, x), math.atan2(-z, math.hypot(x, y))


def perceive(x: np.ndarray) -> Perceived:
    """Read a state vector x_t (eq. 11) the way the pilot uses it."""
    x = np.asarray(x, dtype=float)
    roll = float(x[_IDX["roll_n"]]) * 2.0 * math.pi
    pitch = float(x[_IDX["pitch_n"]]) * math.pi
    b_i, e_i = bearing_elevation(x[_IDX["wp_i_x"] : _IDX["wp_i_z"] + 1], roll, pitch)
    b_n, e_n = bearing_elevation(x[_IDX["wp_next_x"] : _IDX["wp_next_z"] + 1], roll, pitch)
    return Perceived(
        roll_rad=roll,
        pitch_rad=pitch,
        roll_rate_rad_s=float(x[_IDX["roll_rate"]]),
        pitch_rate_rad_s=float(x[_IDX["pitch_rate"]]),
        yaw_rate_rad_s=float(x[_IDX["yaw_rate"]]),
        bearing_i_rad=b_i,
        elevation_i_rad=e_i,
        bearing_next_rad=b_n,
        elevation_next_rad=e_n,
        dist_i_n=float(x[_IDX["dist_i_n"]]),
    )
