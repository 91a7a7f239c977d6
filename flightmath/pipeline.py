"""From telemetry samples to the state x_t: the one path flight and training share.

The companion feeds it live messages; the dataset builder feeds it the same
messages read back from a tlog. Both get identical frames for identical input.
Samples are plain numbers (no pymavlink types), aligned by the vehicle's
``time_boot_ms`` (seconds here).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .estimation import EstimatorConfig, PositionEstimator
from .features import WaypointPass, WaypointSequencer, build_state
from .frames import euler_rates_from_body_rates, rotation_global_to_body
from .tracks import Track


@dataclass(frozen=True)
class Frame:
    """One control frame: the state x_t and what it was built from."""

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


class StatePipeline:
    """Telemetry -> frames. Call ``on_position`` and ``on_attitude`` as messages arrive."""

    def __init__(self, track: Track, estimator: EstimatorConfig | None = None) -> None:
        self.track = track
        self.sequencer = WaypointSequencer(track)
        self.estimator = PositionEstimator(estimator)

    def on_position(self, t_s: float, position_enu: np.ndarray, velocity_enu: np.ndarray) -> None:
        self.estimator.update(t_s, position_enu, velocity_enu)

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
        """A frame for this attitude sample, or None until a position has arrived
        or when the sample is not finite."""
        att = (roll_rad, pitch_rad, yaw_rad, p_rad_s, q_rad_s, r_rad_s)
        if not self.estimator.initialised or not np.all(np.isfinite(att)):
            return None
        pos, vel = self.estimator.predict_to(t_s)
        rates = euler_rates_from_body_rates(roll_rad, pitch_rad, p_rad_s, q_rad_s, r_rad_s)
        t_body = rotation_global_to_body(roll_rad, pitch_rad, yaw_rad)
        passed = self.sequencer.update(pos, t_body, t_s)
        k = self.sequencer.k
        x = build_state(
            roll_rad=roll_rad,
            pitch_rad=pitch_rad,
            yaw_rad=yaw_rad,
            euler_rates_rad_s=rates,
            position_enu=pos,
            wp_i_enu=self.track.waypoint(k),
            wp_next_enu=self.track.waypoint(k + 1),
            leg_m=self.track.leg_m,
        )
        return Frame(
            t_s=t_s,
            x=x,
            position_enu=pos,
            velocity_enu=vel,
            attitude_rad=np.array([roll_rad, pitch_rad, yaw_rad]),
            euler_rates_rad_s=np.array(rates),
            waypoint_k=k,
            passed=passed,
        )
