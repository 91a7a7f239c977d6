"""Stick values <-> RC PWM (SPEC.md section 2, MAVLINK.md "Stick input").

u = [aileron, elevator, rudder] in [-1, 1]; positive = roll right, stick back
(nose up), yaw right. PWM = 1500 + 500 u on channels 1, 2 and 4 (microseconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
    """One stick value in [-1, 1] -> PWM microseconds in [1000, 2000] (clamped), the
    project's default calibration (``ChannelCal``). Non-finite input maps to trim (1500):
    a NaN must never reach an actuator."""
    return (_REVERSED if reversed_ else _DEFAULT).to_pwm(u)


def pwm_to_stick(pwm_us: float, reversed_: bool = False) -> float:
    """PWM microseconds -> stick value in [-1, 1] (out-of-range PWM is clamped)."""
    return (_REVERSED if reversed_ else _DEFAULT).to_stick(pwm_us)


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


# ---------------------------------------------------------------------------
# A vehicle's RC calibration: RCn_MIN, RCn_TRIM, RCn_MAX, RCn_REVERSED
# ---------------------------------------------------------------------------

#: RCn_* parameters read per channel, and ArduPilot's defaults.
RC_PARAM_DEFAULTS = {"MIN": 1100.0, "TRIM": 1500.0, "MAX": 1900.0, "REVERSED": 0.0}
#: The channels whose calibration the companion reads (aileron, elevator, throttle, rudder).
RC_CAL_CHANNELS = (1, 2, 3, 4)


@dataclass(frozen=True)
class ChannelCal:
    """One RC input channel as ArduPlane reads it.

    A stick channel (``RC_Channel::pwm_to_angle_dz_trim`` with no dead zone, as MANUAL
    mode reads the sticks): a stick value u in [-1, 1] is ``trim + u (max - trim)`` above
    trim and ``trim + u (trim - min)`` below, negated first when the channel is reversed.
    The throttle (a range channel, ``pwm_to_range_dz``): throttle t in [0, 1] is
    ``min + t (max - min)``, from max down when reversed; its trim is not used.

    Valid is what ArduPilot accepts: min < max and trim inside [min, max] (``plane.parm``
    and most radio calibrations leave RC3_TRIM = RC3_MIN). A stick channel whose trim is
    at an end cannot move one way: ``sticks_usable`` says so. The defaults are the
    project's 1000-2000 us around 1500 (SPEC.md section 2); ArduPlane's own RCn defaults
    are 1100/1500/1900."""

    min_us: float = float(PWM_MIN_US)
    trim_us: float = float(PWM_TRIM_US)
    max_us: float = float(PWM_MAX_US)
    reversed: bool = False

    def __post_init__(self) -> None:
        vals = (self.min_us, self.trim_us, self.max_us)
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"RC calibration {vals} is not finite")
        if not (800.0 <= self.min_us < self.max_us <= 2200.0
                and self.min_us <= self.trim_us <= self.max_us):  # fmt: skip
            raise ValueError(
                f"RC calibration min {self.min_us:g}, trim {self.trim_us:g}, max "
                f"{self.max_us:g} us: need 800 <= min < max <= 2200 and min <= trim <= max"
            )

    @property
    def centred(self) -> bool:
        """Trim strictly inside (min, max): a stick on this channel can move both ways."""
        return self.min_us < self.trim_us < self.max_us

    def to_pwm(self, u: float) -> int:
        """Stick value -> PWM (clamped to [min, max]; non-finite -> trim)."""
        if not math.isfinite(u):
            return int(round(self.trim_us))
        v = -float(u) if self.reversed else float(u)
        v = min(1.0, max(-1.0, v))
        span = (self.max_us - self.trim_us) if v >= 0 else (self.trim_us - self.min_us)
        return int(round(self.trim_us + v * span))

    def to_stick(self, pwm_us: float) -> float:
        """PWM -> stick value in [-1, 1] (PWM outside [min, max] is clamped; a side of
        zero width, trim at an end, reads 0)."""
        p = min(self.max_us, max(self.min_us, float(pwm_us)))
        if p > self.trim_us:
            u = (p - self.trim_us) / (self.max_us - self.trim_us)
        elif p < self.trim_us:
            u = (p - self.trim_us) / (self.trim_us - self.min_us)
        else:
            u = 0.0
        return -u if self.reversed else u

    def throttle_to_pwm(self, throttle_01: float) -> int:
        """Throttle in [0, 1] -> PWM from min to max (max to min reversed); non-finite ->
        idle (the low end)."""
        t = 0.0 if not np.isfinite(throttle_01) else min(1.0, max(0.0, float(throttle_01)))
        if self.reversed:
            t = 1.0 - t
        return int(round(self.min_us + t * (self.max_us - self.min_us)))

    def to_throttle(self, pwm_us: float) -> float:
        """PWM -> throttle in [0, 1] (clamped), as ArduPlane reads channel 3."""
        p = min(self.max_us, max(self.min_us, float(pwm_us)))
        t = (p - self.min_us) / (self.max_us - self.min_us)
        return 1.0 - t if self.reversed else t


_DEFAULT = ChannelCal()
_REVERSED = ChannelCal(reversed=True)


@dataclass(frozen=True)
class RcCalibration:
    """The calibration of channels 1-4 (aileron, elevator, throttle, rudder)."""

    aileron: ChannelCal = ChannelCal()
    elevator: ChannelCal = ChannelCal()
    throttle: ChannelCal = ChannelCal()
    rudder: ChannelCal = ChannelCal()

    def channel(self, n: int) -> ChannelCal:
        return (self.aileron, self.elevator, self.throttle, self.rudder)[n - 1]

    @property
    def sticks(self) -> tuple[ChannelCal, ChannelCal, ChannelCal]:
        """Aileron, elevator, rudder: the order of u."""
        return (self.aileron, self.elevator, self.rudder)

    def sticks_to_pwm(self, u) -> tuple[int, int, int]:
        """u = [aileron, elevator, rudder] -> PWM of channels 1, 2, 4."""
        return tuple(c.to_pwm(float(v)) for c, v in zip(self.sticks, u, strict=True))

    def stick_problems(self) -> list[str]:
        """Why channels 1, 2 and 4 cannot carry the sticks: a trim at min or max leaves a
        stick only one way to move. Channel 3's trim is never used (throttle is a range)."""
        return [
            f"RC{n} ({name}): trim {c.trim_us:g} us is at an end of {c.min_us:g}-{c.max_us:g} "
            f"us, so the {name} stick could move one way only; set RC{n}_TRIM between them"
            for n, name, c in zip(
                (1, 2, 4), ("aileron", "elevator", "rudder"), self.sticks, strict=True
            )  # fmt: skip
            if not c.centred
        ]

    def pwm_to_sticks(self, pwm_124: np.ndarray) -> np.ndarray:
        """(N, 3) PWM of channels 1, 2, 4 -> (N, 3) stick values (``ChannelCal.to_stick``)."""
        pwm = np.asarray(pwm_124, dtype=float).reshape(-1, 3)
        out = np.empty_like(pwm)
        for j, c in enumerate(self.sticks):  # to_stick's operations, a column at a time
            p = np.where(np.isnan(pwm[:, j]), c.min_us, pwm[:, j])  # max(min, nan) is min
            p = np.minimum(c.max_us, np.maximum(c.min_us, p))
            u = np.zeros(len(p))
            up, down = p > c.trim_us, p < c.trim_us
            u[up] = (p[up] - c.trim_us) / (c.max_us - c.trim_us)
            u[down] = (p[down] - c.trim_us) / (c.trim_us - c.min_us)
            out[:, j] = -u if c.reversed else u
        return out

    @classmethod
    def from_params(cls, params: dict[str, float]) -> RcCalibration:
        """From a vehicle's RCn_MIN/TRIM/MAX/REVERSED (n = 1..4). A channel with none of
        them keeps the project default; one with only some takes ArduPilot's defaults for
        the rest. Raises ValueError naming the channel for an impossible calibration."""
        chans = []
        for n in RC_CAL_CHANNELS:
            got = {k: params.get(f"RC{n}_{k}") for k in RC_PARAM_DEFAULTS}
            if all(v is None for v in got.values()):
                chans.append(ChannelCal())
                continue
            if all(got[k] is None for k in ("MIN", "TRIM", "MAX")):
                chans.append(ChannelCal(reversed=bool(got["REVERSED"])))
                continue
            v = {k: RC_PARAM_DEFAULTS[k] if x is None else float(x) for k, x in got.items()}
            try:
                chans.append(ChannelCal(v["MIN"], v["TRIM"], v["MAX"], bool(v["REVERSED"])))
            except ValueError as exc:
                raise ValueError(f"RC{n}: {exc}") from exc
        return cls(*chans)

    def to_params(self) -> dict[str, float]:
        out = {}
        for n in RC_CAL_CHANNELS:
            c = self.channel(n)
            out.update({f"RC{n}_MIN": c.min_us, f"RC{n}_TRIM": c.trim_us,
                        f"RC{n}_MAX": c.max_us, f"RC{n}_REVERSED": float(c.reversed)})  # fmt: skip
        return out

    @staticmethod
    def param_names() -> list[str]:
        return [f"RC{n}_{k}" for n in RC_CAL_CHANNELS for k in RC_PARAM_DEFAULTS]
