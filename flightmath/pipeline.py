"""From telemetry samples to the state x_t: the one path flight and training share.

The companion feeds it live messages; the dataset builder feeds it the same
messages read back from a tlog. Both get identical frames for identical input.
Samples are plain numbers (no pymavlink types), aligned by the vehicle's
``time_boot_ms``: use ``on_local_position_ned`` / ``on_attitude_ms`` with the
message fields as they are on the wire, so both sides convert them the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .estimation import EstimatorConfig, PositionEstimator
from .features import body_vector, state_tuple
from .frames import YawUnwrapper, euler_rates_from_body_rates, rotation_rows
from .sequencer import WaypointPass, WaypointSequencer
from .tracks import Track


def boot_ms_to_s(time_boot_ms: int) -> float:
    """MAVLink ``time_boot_ms`` (simulation time on the bridge) -> seconds."""
    return time_boot_ms / 1000.0


@dataclass(slots=True)
class Frame:
    """One control frame: the state x_t and what it was built from. Read-only by
    convention (not ``frozen``: a frozen dataclass's ``__init__`` costs about 7x a plain
    one's, and a frame is made 10 times a second live and for every row of a dataset;
    ``dataclasses.replace`` makes a changed copy)."""

    t_s: float
    """Vehicle time (time_boot_ms / 1000) of the attitude sample, s."""
    x: np.ndarray
    """The 12-D state (eq. 11)."""
    position_enu: np.ndarray
    """Estimated position at t_s, m (east, north, up)."""
    velocity_enu: np.ndarray
    """Estimated velocity at t_s, m/s."""
    attitude_rad: np.ndarray
    """(roll, pitch, yaw), rad."""
    euler_rates_rad_s: np.ndarray
    """(roll_rate, pitch_rate, yaw_rate), rad/s."""
    waypoint_k: int
    """Waypoints passed before this frame (index of the current one along the track)."""
    passed: WaypointPass | None
    """The waypoint passed on this frame, if any."""
    yaw_unwrapped_rad: float = math.nan
    """Yaw made continuous across +-pi since the pipeline started, rad."""
    position_age_s: float = 0.0
    """t_s minus the time of the last position measurement, s (> 0: extrapolated)."""
    t_global_to_body: np.ndarray | None = None
    """T(roll, pitch, yaw) of eq. 3 (3x3), as used for this frame's waypoint vectors."""


FrameValues = tuple
"""``StatePipeline.frame_values``: (t_s, x (12 floats), position (3), velocity (3),
attitude (roll, pitch, yaw), Euler rates (3), T's rows (``frames.rotation_rows``), waypoint_k, passed, yaw_unwrapped_rad,
position_age_s): a ``Frame``'s fields as plain numbers, in this order."""


class StatePipeline:
    """Telemetry -> frames. Call ``on_position`` and ``on_attitude`` as messages arrive."""

    def __init__(
        self,
        track: Track,
        estimator: EstimatorConfig | None = None,
        *,
        ned_origin_enu_m: np.ndarray | None = None,
        kalman: str = "axes",
    ) -> None:
        """``ned_origin_enu_m``: where the vehicle's LOCAL_POSITION_NED origin (its EKF
        origin) lies in the track frame (``flightmath.geo.local_origin_offset``); zero when
        it is the track origin at 0 m MSL, as on bcpilot's bridge. ``kalman``: which
        implementation of the position filter (``flightmath.estimation.KALMAN_FILTERS``)."""
        self.track = track
        self._ned_e, self._ned_n, self._ned_u = (
            (0.0, 0.0, 0.0) if ned_origin_enu_m is None else (float(v) for v in ned_origin_enu_m)
        )
        self.sequencer = WaypointSequencer(track)
        self.estimator = PositionEstimator(estimator, kalman=kalman)
        self._yaw = YawUnwrapper()
        self._last_t_s: float | None = None

    def on_position(self, t_s: float, position_enu: np.ndarray, velocity_enu: np.ndarray) -> None:
        """A position/velocity measurement in the local ENU frame at vehicle time t_s."""
        self.estimator.update(t_s, position_enu, velocity_enu)

    def on_local_position_ned(
        self,
        time_boot_ms: int,
        x_m: float,
        y_m: float,
        z_m: float,
        vx_m_s: float,
        vy_m_s: float,
        vz_m_s: float,
    ) -> None:
        """LOCAL_POSITION_NED fields as sent (x north, y east, z down, from the EKF origin)."""
        self.estimator.update_floats(
            boot_ms_to_s(time_boot_ms),
            y_m + self._ned_e,
            x_m + self._ned_n,
            self._ned_u - z_m,
            vy_m_s,
            vx_m_s,
            -vz_m_s,
        )

    def on_attitude_ms(
        self,
        time_boot_ms: int,
        roll_rad: float,
        pitch_rad: float,
        yaw_rad: float,
        rollspeed_rad_s: float,
        pitchspeed_rad_s: float,
        yawspeed_rad_s: float,
    ) -> Frame | None:
        """ATTITUDE fields as sent (the speeds are body rates p, q, r)."""
        return self.on_attitude(
            boot_ms_to_s(time_boot_ms),
            roll_rad,
            pitch_rad,
            yaw_rad,
            rollspeed_rad_s,
            pitchspeed_rad_s,
            yawspeed_rad_s,
        )

    def on_attitude(
        self,
        t_s: float,
        roll_rad: float,
        pitch_rad: float,
        yaw_rad: float,
        p_rad_s: float,
        q_rad_s: float,
        r_rad_s: float,
    ) -> Frame | None:
        """A frame for this attitude sample, or None until a position has arrived,
        when the sample is not finite, or when it is not newer than the last frame
        (lockstep re-publishes frame 0 until the first command; a pipeline is one
        episode, so time going back means a new pipeline is needed)."""
        v = self.frame_values(t_s, roll_rad, pitch_rad, yaw_rad, p_rad_s, q_rad_s, r_rad_s)
        if v is None:
            return None
        _t, x, pos, vel, att, rates, rows, k, passed, yaw_unwrapped, age = v
        return Frame(
            t_s=t_s,
            x=np.array(x),
            position_enu=np.array(pos),
            velocity_enu=np.array(vel),
            attitude_rad=np.array(att),
            euler_rates_rad_s=np.array(rates),
            waypoint_k=k,
            passed=passed,
            yaw_unwrapped_rad=yaw_unwrapped,
            position_age_s=age,
            t_global_to_body=np.array(rows),
        )

    def frame_values(
        self,
        t_s: float,
        roll_rad: float,
        pitch_rad: float,
        yaw_rad: float,
        p_rad_s: float,
        q_rad_s: float,
        r_rad_s: float,
    ) -> FrameValues | None:
        """``on_attitude``'s frame as plain numbers (``FrameValues``), without the arrays:
        what the dataset builder collects into columns. The one implementation of a
        frame; ``on_attitude`` wraps it."""
        isfinite = math.isfinite
        if not (
            self.estimator.initialised
            and isfinite(roll_rad)
            and isfinite(pitch_rad)
            and isfinite(yaw_rad)
            and isfinite(p_rad_s)
            and isfinite(q_rad_s)
            and isfinite(r_rad_s)
        ):
            return None
        if self._last_t_s is not None and t_s <= self._last_t_s:
            return None
        self._last_t_s = t_s
        p, vel = self.estimator.predict_floats(t_s)
        rates = euler_rates_from_body_rates(roll_rad, pitch_rad, p_rad_s, q_rad_s, r_rad_s)
        rows = rotation_rows(roll_rad, pitch_rad, yaw_rad)
        passed = self.sequencer.update_floats(p, rows, t_s, bank_rad=roll_rad)
        k = self.sequencer.k
        track = self.track
        x = state_tuple(
            roll_rad,
            pitch_rad,
            rates,
            body_vector(rows, track.waypoint_floats(k), p),
            body_vector(rows, track.waypoint_floats(k + 1), p),
            track.leg_m,
        )
        return (
            t_s,
            x,
            p,
            vel,
            (roll_rad, pitch_rad, yaw_rad),
            rates,
            rows,
            k,
            passed,
            self._yaw.update(yaw_rad),
            t_s - float(self.estimator.t_s),
        )
