"""Stick inputs with ArduPilot semantics (MAVLINK.md "Stick input").

RC_CHANNELS_OVERRIDE and MANUAL_CONTROL drive the same per-channel override
slots. A slot lapses ``timeout_s`` (RC_OVERRIDE_TIME, simulation time) after
its last update and the channel returns to neutral (trim for the sticks, the
configured constant throttle for channel 3). There is no radio, so a
released channel is neutral too.
"""

from __future__ import annotations

import dataclasses

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from flightmath.sticks import PWM_MAX_US, PWM_MIN_US, PWM_TRIM_US, RcCalibration

from .counters import Rejects

N_SLOTS = 16
INT16_MAX = 32767
#: channels 9..16 of RC_CHANNELS_OVERRIDE (MAVLink 2 extension fields)
_EXT_FIELDS = tuple(f"chan{i}_raw" for i in range(9, 19))


class StickInputs:
    """Override slots for RC channels 1..16, their timeouts, and the applied stick."""

    def __init__(
        self,
        *,
        rejects: Rejects,
        gcs_sysid: int = 255,
        vehicle_sysid: int = 1,
        timeout_s: float = 3.0,
        reversed_: tuple[bool, bool, bool, bool] = (False, False, False, False),
    ) -> None:
        self.rejects = rejects
        self.gcs_sysid = gcs_sysid
        self.vehicle_sysid = vehicle_sysid
        self.timeout_s = timeout_s
        self.cal = RcCalibration()
        """RCn_MIN/TRIM/MAX/REVERSED, applied as ArduPlane applies them to override values."""
        self.reversed = reversed_
        self.pwm: list[int | None] = [None] * N_SLOTS
        self.t_set: list[float] = [0.0] * N_SLOTS
        self.accepted = 0

    def reset(self) -> None:
        self.pwm = [None] * N_SLOTS
        self.accepted = 0

    # -- messages -----------------------------------------------------------
    def on_rc_override(self, m, now_s: float) -> bool:
        """Apply RC_CHANNELS_OVERRIDE; True when accepted (GCS id, our target)."""
        if m.get_srcSystem() != self.gcs_sysid:
            self.rejects.add("override_not_gcs")
            return False
        if m.target_system != self.vehicle_sysid:
            self.rejects.add("override_wrong_target")
            return False
        for i in range(8):
            v = getattr(m, f"chan{i + 1}_raw")
            if v == 65535:
                continue
            if v == 0:
                self.pwm[i] = None
            else:
                self._set(i, v, now_s, "pwm_out_of_range")
        for i, name in enumerate(_EXT_FIELDS[: N_SLOTS - 8]):
            v = getattr(m, name, 0)
            if v in (0, 65535):
                continue
            if v == 65534:
                self.pwm[8 + i] = None
            else:
                self._set(8 + i, v, now_s, "pwm_out_of_range")
        self.accepted += 1
        return True

    def on_manual_control(self, m, now_s: float) -> bool:
        """MANUAL_CONTROL: y roll, x pitch (positive = stick forward = nose down), r yaw,
        z throttle 0..1000; INT16_MAX releases an axis. Same slots and timeout."""
        if m.get_srcSystem() != self.gcs_sysid:
            self.rejects.add("manual_not_gcs")
            return False
        if m.target != self.vehicle_sysid:
            self.rejects.add("manual_wrong_target")
            return False
        for ch, v, scale in ((0, m.y, 0.5), (1, m.x, -0.5), (3, m.r, 0.5)):
            if v == INT16_MAX:
                self.pwm[ch] = None
                continue
            if not -1000 <= v <= 1000:
                self.rejects.add("manual_out_of_range")
                v = max(-1000, min(1000, v))
            self._set(ch, int(round(PWM_TRIM_US + scale * v)), now_s, "manual_out_of_range")
        if m.z == INT16_MAX:
            self.pwm[2] = None
        else:
            z = m.z
            if not 0 <= z <= 1000:
                self.rejects.add("manual_out_of_range")
                z = max(0, min(1000, z))
            self._set(2, PWM_MIN_US + z, now_s, "manual_out_of_range")
        self.accepted += 1
        return True

    def _set(self, i: int, v: int, now_s: float, counter: str) -> None:
        if not PWM_MIN_US <= v <= PWM_MAX_US:
            self.rejects.add(counter)
            v = max(PWM_MIN_US, min(PWM_MAX_US, v))
        self.pwm[i] = v
        self.t_set[i] = now_s

    # -- applied values -----------------------------------------------------
    def expire(self, now_s: float) -> None:
        """Lapse overrides older than the timeout (negative timeout: never)."""
        if self.timeout_s < 0:
            return
        for i, v in enumerate(self.pwm):
            if v is not None and now_s - self.t_set[i] > self.timeout_s:
                self.pwm[i] = None

    def channel_pwm(self, throttle_pwm_us: int) -> list[int]:
        """Applied PWM of channels 1..16 (neutral where nothing overrides)."""
        out = [PWM_TRIM_US if v is None else v for v in self.pwm]
        if self.pwm[2] is None:
            out[2] = throttle_pwm_us
        return out

    @property
    def reversed(self) -> tuple[bool, bool, bool, bool]:
        """RC1..RC4_REVERSED."""
        return tuple(self.cal.channel(n).reversed for n in (1, 2, 3, 4))

    @reversed.setter
    def reversed(self, flags) -> None:
        chans = [dataclasses.replace(self.cal.channel(n), reversed=bool(f))
                 for n, f in zip((1, 2, 3, 4), flags, strict=True)]  # fmt: skip
        self.cal = RcCalibration(*chans)

    def set_calibration(self, n: int, **fields) -> None:
        """Change channel n's min_us / trim_us / max_us (ValueError if impossible)."""
        chans = [self.cal.channel(k) for k in (1, 2, 3, 4)]
        chans[n - 1] = dataclasses.replace(chans[n - 1], **fields)
        self.cal = RcCalibration(*chans)

    def sticks(self) -> tuple[float, float, float]:
        """u = (aileron, elevator, rudder) from channels 1, 2, 4 through RCn_MIN, RCn_TRIM,
        RCn_MAX and RCn_REVERSED (a released channel is neutral)."""
        p, c = self.pwm, self.cal
        a = 0.0 if p[0] is None else c.aileron.to_stick(p[0])
        e = 0.0 if p[1] is None else c.elevator.to_stick(p[1])
        r = 0.0 if p[3] is None else c.rudder.to_stick(p[3])
        return (a, e, r)

    def throttle(self) -> float | None:
        """Channel 3 override as throttle 0..1, if any: RC3_MIN..RC3_MAX, reversed by
        RC3_REVERSED, as ArduPlane reads its throttle (RC3_TRIM is not used)."""
        v = self.pwm[2]
        return None if v is None else self.cal.throttle.to_throttle(v)

    def idle_throttle_pwm(self, throttle_01: float) -> int:
        """The PWM channel 3 would carry for a throttle, through RC3's calibration."""
        return self.cal.throttle.throttle_to_pwm(throttle_01)


MSG_OVERRIDE = mavlink2.MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE
MSG_MANUAL = mavlink2.MAVLINK_MSG_ID_MANUAL_CONTROL
