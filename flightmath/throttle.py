"""Holding airspeed with the throttle (a PI controller; pure math, no I/O).

On a real ArduPlane in MANUAL mode the radio's throttle passes straight through: there is
no trimmed constant throttle as on the bridge. A companion that flies only the sticks must
then leave channel 3 to the pilot, hold a constant PWM, or hold an airspeed itself
(docs/companion.md, "Throttle"). This is the last: throttle = trim + kp e + ki ∫e, with
e = target - airspeed, clamped to [0, 1], and the integral frozen while the output is
clamped (anti-windup).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class AirspeedHoldConfig:
    target_m_s: float | None = None
    """Airspeed to hold, m/s (VFR_HUD airspeed); None: off."""
    trim: float = 0.6
    """Throttle at zero error, 0..1."""
    kp: float = 0.02
    """Throttle per m/s of error."""
    ki: float = 0.004
    """Throttle per m/s of error per second."""

    def __post_init__(self) -> None:
        if self.target_m_s is not None and not self.target_m_s > 0:
            raise ValueError(f"airspeed_hold.target_m_s must be > 0 or null, got {self.target_m_s}")
        if not 0.0 <= self.trim <= 1.0:
            raise ValueError(f"airspeed_hold.trim must be in [0, 1], got {self.trim}")
        if self.kp < 0 or self.ki < 0:
            raise ValueError("airspeed_hold.kp and ki must be >= 0")


class AirspeedHold:
    """throttle(t_s, airspeed_m_s) -> 0..1, fed at the airspeed's own rate."""

    def __init__(self, cfg: AirspeedHoldConfig) -> None:
        if cfg.target_m_s is None:
            raise ValueError("AirspeedHold needs a target airspeed")
        self.cfg = cfg
        self.integral = 0.0
        self._last_t_s: float | None = None
        self.throttle = cfg.trim

    def update(self, t_s: float, airspeed_m_s: float) -> float:
        if not math.isfinite(airspeed_m_s):
            return self.throttle  # keep the last command on a bad reading
        c = self.cfg
        err = c.target_m_s - airspeed_m_s
        dt = 0.0 if self._last_t_s is None else max(0.0, t_s - self._last_t_s)
        self._last_t_s = t_s
        candidate = self.integral + err * dt
        raw = c.trim + c.kp * err + c.ki * candidate
        out = min(1.0, max(0.0, raw))
        if out == raw or (raw > 1.0 and err < 0) or (raw < 0.0 and err > 0):
            self.integral = candidate  # integrate only where it does not wind up
        self.throttle = out
        return out
