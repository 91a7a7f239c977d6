"""What stands between a policy and a real vehicle (issue "Safety").

- ``sanitize_action``: a non-finite, wrongly shaped or failing policy output
  becomes neutral (counted); a finite one is clipped into [-1, 1] (counted).
- ``Watchdog``: vehicle HEARTBEAT loss and stale ATTITUDE, on the wall clock
  (they are about the link, not about simulated time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightmath.features import N_ACTIONS
from flightmath.sticks import RcCalibration

_DEFAULT_CAL = RcCalibration()


@dataclass
class ActionCounters:
    """How often the companion had to overrule the policy."""

    replaced_non_finite: int = 0
    """Outputs with NaN/inf, replaced by neutral."""
    replaced_bad_shape: int = 0
    """Outputs that were not 3 numbers, replaced by neutral."""
    replaced_exception: int = 0
    """Policy calls that raised, replaced by neutral."""
    clipped: int = 0
    """Finite outputs outside [-1, 1], clipped."""

    @property
    def replaced(self) -> int:
        return self.replaced_non_finite + self.replaced_bad_shape + self.replaced_exception


def sanitize_action(u: object, counters: ActionCounters) -> tuple[np.ndarray, str | None]:
    """(u in [-1, 1]^3, None) or (neutral, reason) for a bad output."""
    if type(u) is np.ndarray and u.dtype == np.float64 and u.shape == (N_ACTIONS,):
        # the common case, checked on three Python floats (the same tests, faster)
        a, e, r = u.tolist()
        if math.isfinite(a) and math.isfinite(e) and math.isfinite(r):
            if abs(a) > 1.0 or abs(e) > 1.0 or abs(r) > 1.0:
                counters.clipped += 1
                return np.clip(u, -1.0, 1.0), None
            return u, None
    try:
        arr = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        counters.replaced_bad_shape += 1
        return np.zeros(N_ACTIONS), f"policy output {u!r} is not numeric"
    if arr.shape != (N_ACTIONS,):
        counters.replaced_bad_shape += 1
        return np.zeros(N_ACTIONS), f"policy output has shape {arr.shape}, expected (3,)"
    if not np.all(np.isfinite(arr)):
        counters.replaced_non_finite += 1
        return np.zeros(N_ACTIONS), f"policy output {arr.tolist()} is not finite"
    if np.any(np.abs(arr) > 1.0):
        counters.clipped += 1
        arr = np.clip(arr, -1.0, 1.0)
    return arr, None


def action_to_pwm(u: np.ndarray, cal: RcCalibration = _DEFAULT_CAL) -> tuple[int, int, int]:
    """Sanitised [aileron, elevator, rudder] -> PWM for channels 1, 2, 4, through the
    vehicle's RCn_MIN / RCn_TRIM / RCn_MAX / RCn_REVERSED (``cal``)."""
    return cal.sticks_to_pwm(u)


class Watchdog:
    """Wall-clock supervision of the vehicle's HEARTBEAT and ATTITUDE stream."""

    def __init__(self, *, heartbeat_loss_s: float, stale_attitude_s: float, now_s: float) -> None:
        self.heartbeat_loss_s = heartbeat_loss_s
        self.stale_attitude_s = stale_attitude_s
        self.last_heartbeat_s = now_s
        self.last_attitude_s = now_s
        self.stale = False
        self.stale_events = 0

    def heartbeat(self, now_s: float) -> None:
        self.last_heartbeat_s = now_s

    def attitude(self, now_s: float) -> bool:
        """Note an ATTITUDE; True if this ends a stale period."""
        self.last_attitude_s = now_s
        if self.stale:
            self.stale = False
            return True
        return False

    def heartbeat_lost(self, now_s: float) -> bool:
        return now_s - self.last_heartbeat_s > self.heartbeat_loss_s

    def check_stale(self, now_s: float) -> bool:
        """True exactly when telemetry has just become stale."""
        if not self.stale and now_s - self.last_attitude_s > self.stale_attitude_s:
            self.stale = True
            self.stale_events += 1
            return True
        return False

    def silence_s(self, now_s: float) -> float:
        return now_s - self.last_attitude_s if math.isfinite(self.last_attitude_s) else math.inf


class EnvelopeMonitor:
    """Bank, pitch and altitude limits (``EnvelopeConfig``): counts each entry into a
    breach, per limit, and remembers the first one."""

    KINDS = ("bank", "pitch", "altitude")

    def __init__(self, cfg, track_mean_alt_m: float) -> None:
        self.cfg = cfg
        self.track_mean_alt_m = float(track_mean_alt_m)
        self.events = dict.fromkeys(self.KINDS, 0)
        self.first: dict | None = None
        self._outside: set[str] = set()

    def check(self, t_s: float, roll_rad: float, pitch_rad: float, alt_m: float) -> list[str]:
        """New breaches on this frame, described (empty when inside, or still outside)."""
        c = self.cfg
        values = {
            "bank": (math.degrees(abs(roll_rad)), c.max_bank_deg, "deg"),
            "pitch": (math.degrees(abs(pitch_rad)), c.max_pitch_deg, "deg"),
            "altitude": (abs(alt_m - self.track_mean_alt_m), c.alt_band_m, "m from the track"),
        }
        new = []
        for kind, (v, limit, unit) in values.items():
            if not math.isfinite(v):
                continue
            if v > limit:
                if kind not in self._outside:
                    self._outside.add(kind)
                    self.events[kind] += 1
                    text = f"{kind} {v:.0f} {unit} beyond the limit of {limit:g}"
                    new.append(text)
                    if self.first is None:
                        self.first = {"kind": kind, "value": round(v, 2), "limit": limit,
                                      "t_s": round(float(t_s), 2), "text": text}  # fmt: skip
            else:
                self._outside.discard(kind)
        return new
