"""Stick values <-> RC PWM (SPEC.md section 2, MAVLINK.md "Stick input").

u = [aileron, elevator, rudder] in [-1, 1]; positive = roll right, stick back
(nose up), yaw right. PWM = 1500 + 500 u on channels 1, 2 and 4 (microseconds).
"""

from __future__ import annotations

import numpy as np

PWM_MIN_US = 1000
PWM_MAX_US = 2000
PWM_TRIM_US = 1500
PWM_HALF_RANGE_US = 500
#: RC channel (1-based) carrying each stick axis.
STICK_CHANNELS = {"aileron": 1, "elevator": 2, "throttle": 3, "rudder": 4}
#: Channel 8 is ArduPlane's flight-mode channel: a companion never touches it.
MODE_CHANNEL = 8
#: RC_CHANNELS_OVERRIDE channels 1-8: 0 releases the channel, 65535 leaves it alone.
OVERRIDE_RELEASE = 0
OVERRIDE_IGNORE = 65535


def stick_to_pwm(u: float, reversed_: bool = False) -> int:
    """One stick value in [-1, 1] -> PWM microseconds in [1000, 2000] (clamped).

    Non-finite input maps to trim (1500): a NaN must never reach an actuator.
    """
    if not np.isfinite(u):
        return PWM_TRIM_US
    v = -u if reversed_ else u
    v = min(1.0, max(-1.0, float(v)))
    return int(round(PWM_TRIM_US + PWM_HALF_RANGE_US * v))


def pwm_to_stick(pwm_us: float, reversed_: bool = False) -> float:
    """PWM microseconds -> stick value in [-1, 1] (out-of-range PWM is clamped)."""
    p = min(float(PWM_MAX_US), max(float(PWM_MIN_US), float(pwm_us)))
    u = (p - PWM_TRIM_US) / PWM_HALF_RANGE_US
    return -u if reversed_ else u


def throttle_to_pwm(throttle_01: float) -> int:
    """Throttle in [0, 1] -> PWM in [1000, 2000]."""
    if not np.isfinite(throttle_01):
        return PWM_MIN_US
    t = min(1.0, max(0.0, float(throttle_01)))
    return int(round(PWM_MIN_US + 1000 * t))


def pwm_to_throttle(pwm_us: float) -> float:
    """PWM in [1000, 2000] -> throttle in [0, 1] (clamped)."""
    p = min(float(PWM_MAX_US), max(float(PWM_MIN_US), float(pwm_us)))
    return (p - PWM_MIN_US) / 1000.0
