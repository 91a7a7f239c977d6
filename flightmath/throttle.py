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
    """Airspeed to hold, m/s (VFR_HUD airspeed); None: off, unless ``from_vehicle``."""
    trim: float = 0.6
    """Throttle at zero error, 0..1."""
    kp: float = 0.02
    """Throttle per m/s of error."""
    ki: float = 0.004
    """Throttle per m/s of error per second."""
    from_vehicle: bool = False
    """Fit the hold to the vehicle (``fit_to_vehicle``): its cruise airspeed as the target
    (unless ``target_m_s`` is set), TRIM_THROTTLE as the trim, THR_MIN/THR_MAX as limits."""
    min_throttle: float = 0.0
    """Lowest throttle the hold commands, 0..1."""
    max_throttle: float = 1.0
    """Highest throttle the hold commands, 0..1."""

    def __post_init__(self) -> None:
        if self.target_m_s is not None and not self.target_m_s > 0:
            raise ValueError(f"airspeed_hold.target_m_s must be > 0 or null, got {self.target_m_s}")
        if not 0.0 <= self.min_throttle < self.max_throttle <= 1.0:
            raise ValueError(
                f"airspeed_hold.min_throttle {self.min_throttle} and max_throttle "
                f"{self.max_throttle}: need 0 <= min < max <= 1"
            )
        if not self.min_throttle <= self.trim <= self.max_throttle:
            raise ValueError(
                f"airspeed_hold.trim must be in [{self.min_throttle}, {self.max_throttle}], "
                f"got {self.trim}"
            )
        if self.kp < 0 or self.ki < 0:
            raise ValueError("airspeed_hold.kp and ki must be >= 0")

    @property
    def enabled(self) -> bool:
        return self.target_m_s is not None or self.from_vehicle


#: ArduPlane's airspeed parameters, newest name first (4.5 renamed them): m/s unless noted.
CRUISE_PARAMS = ("AIRSPEED_CRUISE", "TRIM_ARSPD_CM")  # TRIM_ARSPD_CM in cm/s
MIN_PARAMS = ("AIRSPEED_MIN", "ARSPD_FBW_MIN")
MAX_PARAMS = ("AIRSPEED_MAX", "ARSPD_FBW_MAX")
#: Throttle parameters, in percent.
THROTTLE_PARAMS = ("TRIM_THROTTLE", "THR_MIN", "THR_MAX")
VEHICLE_PARAMS = (*CRUISE_PARAMS, *MIN_PARAMS, *MAX_PARAMS, *THROTTLE_PARAMS)


def _first(params: dict, names: tuple[str, ...]) -> tuple[str, float] | None:
    for n in names:
        v = params.get(n)
        if v is not None and math.isfinite(v):
            return n, float(v)
    return None


def fit_to_vehicle(cfg: AirspeedHoldConfig, params: dict) -> tuple[AirspeedHoldConfig, list[str]]:
    """The hold fitted to a vehicle's parameters, and what was taken from where.

    Target: ``cfg.target_m_s`` if set, else AIRSPEED_CRUISE (or TRIM_ARSPD_CM / 100),
    clamped into [AIRSPEED_MIN, AIRSPEED_MAX] (or ARSPD_FBW_MIN/MAX). Trim and limits:
    TRIM_THROTTLE, THR_MIN, THR_MAX in percent (THR_MIN < 0 is reverse thrust: 0 here).
    Raises ValueError naming the parameters when no target can be found."""
    notes: list[str] = []
    target = cfg.target_m_s
    cruise = _first(params, CRUISE_PARAMS)
    if target is None:
        if cruise is None:
            raise ValueError(
                f"airspeed_hold.from_vehicle: the vehicle reported none of "
                f"{', '.join(CRUISE_PARAMS)}; set airspeed_hold.target_m_s"
            )
        name, v = cruise
        target = v / 100.0 if name.endswith("_CM") else v
        notes.append(f"target {target:g} m/s from {name}")
    lo, hi = _first(params, MIN_PARAMS), _first(params, MAX_PARAMS)
    if lo is not None and hi is not None and 0 < lo[1] < hi[1]:
        clamped = min(hi[1], max(lo[1], target))
        if clamped != target:
            notes.append(f"target {target:g} m/s outside {lo[0]}..{hi[0]}: {clamped:g} m/s")
        target = clamped
    thr = {n: params.get(n) for n in THROTTLE_PARAMS}
    t_min = cfg.min_throttle if thr["THR_MIN"] is None else min(1.0, max(0.0, thr["THR_MIN"] / 100))
    t_max = cfg.max_throttle if thr["THR_MAX"] is None else min(1.0, thr["THR_MAX"] / 100.0)
    if not t_min < t_max:
        raise ValueError(f"the vehicle's THR_MIN {thr['THR_MIN']} / THR_MAX {thr['THR_MAX']} "
                         "leave no throttle range")  # fmt: skip
    trim = cfg.trim if thr["TRIM_THROTTLE"] is None else thr["TRIM_THROTTLE"] / 100.0
    trim = min(t_max, max(t_min, trim))
    notes.append(f"trim {trim:.2f}, limits {t_min:.2f}..{t_max:.2f}"
                 + ("" if thr["TRIM_THROTTLE"] is None else " from TRIM_THROTTLE, THR_MIN/MAX"))  # fmt: skip
    fitted = AirspeedHoldConfig(
        target_m_s=target, trim=trim, kp=cfg.kp, ki=cfg.ki, from_vehicle=True,
        min_throttle=t_min, max_throttle=t_max,
    )  # fmt: skip
    return fitted, notes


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
        lo, hi = c.min_throttle, c.max_throttle
        out = min(hi, max(lo, raw))
        if out == raw or (raw > hi and err < 0) or (raw < lo and err > 0):
            self.integral = candidate  # integrate only where it does not wind up
        self.throttle = out
        return out
