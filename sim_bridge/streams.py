"""Telemetry stream rates (MAVLINK.md "Telemetry the vehicle streams").

Intervals are in simulation time and checked once per control frame, so a
stream can run at most at the frame rate (10 Hz by default); a faster
request is served at the frame rate. ``SET_MESSAGE_INTERVAL`` sets one
message; ``REQUEST_DATA_STREAM`` sets a whole ArduPilot group and overrides
earlier per-message intervals, as on real vehicles.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

M = mavlink2

#: Streamable messages in publishing order; ATTITUDE is last ("frame complete").
ORDER = (
    "SYS_STATUS",
    "SYSTEM_TIME",
    "SERVO_OUTPUT_RAW",
    "VFR_HUD",
    "GLOBAL_POSITION_INT",
    "LOCAL_POSITION_NED",
    "RC_CHANNELS",
    "ATTITUDE",
)
MSG_ID = {name: getattr(M, f"MAVLINK_MSG_ID_{name}") for name in ORDER}
NAME_OF_ID = {v: k for k, v in MSG_ID.items()}
GROUPS = {
    M.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE",),
    M.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),
    M.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    M.MAV_DATA_STREAM_RC_CHANNELS: ("RC_CHANNELS", "SERVO_OUTPUT_RAW"),
    M.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS",),
    M.MAV_DATA_STREAM_EXTRA3: ("SYSTEM_TIME",),
}
GROUPS[M.MAV_DATA_STREAM_ALL] = ORDER


class StreamSchedule:
    """Per-message rates and next-due times, in simulation seconds."""

    def __init__(
        self, default_rates_hz: dict[str, float], pinned: frozenset[str] = frozenset()
    ) -> None:
        unknown = (set(default_rates_hz) | set(pinned)) - set(ORDER)
        if unknown:
            raise ValueError(f"not streamable: {sorted(unknown)}")
        self.defaults = {n: float(default_rates_hz.get(n, 0.0)) for n in ORDER}
        self.rate_hz = dict(self.defaults)
        self.next_due_s = dict.fromkeys(ORDER, 0.0)
        #: Sent every frame whatever a peer requests (lockstep: the frame's own telemetry;
        #: one GCS's REQUEST_DATA_STREAM must not starve the pilot or the recorder).
        self.pinned = frozenset(pinned)

    def reset_clock(self) -> None:
        """A new episode: everything due at t = 0."""
        self.next_due_s = dict.fromkeys(ORDER, 0.0)

    def set_interval_us(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL semantics: 0 default, -1 stop, > 0 interval; False if unknown."""
        name = NAME_OF_ID.get(int(msg_id))
        if name is None or not math.isfinite(interval_us) or interval_us < -1:
            return False
        if interval_us == 0:
            self.rate_hz[name] = self.defaults[name]
        elif interval_us < 0:
            self.rate_hz[name] = 0.0
        else:
            self.rate_hz[name] = 1e6 / interval_us
        return True

    def interval_us(self, msg_id: int) -> int | None:
        name = NAME_OF_ID.get(int(msg_id))
        if name is None:
            return None
        r = self.rate_hz[name]
        return -1 if r <= 0 else int(round(1e6 / r))

    def request_data_stream(self, stream_id: int, rate_hz: float, start: bool) -> bool:
        names = GROUPS.get(int(stream_id))
        if names is None:
            return False
        for n in names:
            self.rate_hz[n] = float(rate_hz) if start and rate_hz > 0 else 0.0
        return True

    def active(self) -> list[str]:
        """Every message with a rate > 0, in publishing order."""
        return [n for n in ORDER if self.rate_hz[n] > 0 or n in self.pinned]

    def due(self, t_s: float) -> list[str]:
        """Messages due at frame time ``t_s``, in publishing order (advances their timers)."""
        out = []
        eps = 1e-6
        for n in ORDER:
            if n in self.pinned:
                out.append(n)
                continue
            r = self.rate_hz[n]
            if r <= 0:
                continue
            nd = self.next_due_s[n]
            if t_s + eps >= nd:
                out.append(n)
                step = 1.0 / r
                nd += step
                if nd <= t_s + eps:  # faster than the frame rate, or a late start
                    nd = t_s + step
                self.next_due_s[n] = nd
        return out
