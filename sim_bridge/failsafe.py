"""ArduPlane's GCS failsafe and its MAV_STATE_CRITICAL, emulated (issue 9, "Failsafes").

What ArduPlane does (GCS_Common.cpp ``handle_heartbeat``; Plane's RC override and
MANUAL_CONTROL handlers):

- a HEARTBEAT from the system id in MAV_GCS_SYSID (of any type or component), and every
  RC_CHANNELS_OVERRIDE or MANUAL_CONTROL it accepts from it, mark the ground station as
  seen (``sysid_myggcs_seen``);
- with FS_GCS_ENABL set, once the ground station has been seen, silence from it for
  FS_GCS_TIMEOUT seconds triggers the GCS failsafe;
- while any failsafe is triggered HEARTBEAT reports MAV_STATE_CRITICAL, ahead of a crash's
  EMERGENCY (``vehicle_system_status``).

So a companion that commands by RC override, which ArduPlane accepts only from
MAV_GCS_SYSID, counts as the ground station for this failsafe: while it commands, the loss
of a real ground station's link is not detected (docs/companion.md, "Failsafes"). The bridge
has no RTL to fly; in failsafe it reports CRITICAL and says so in a STATUSTEXT, and the
override timeout (RC_OVERRIDE_TIME) centres the sticks as before. ``SIM_FAILSAFE 1``
forces the failsafe on, as SITL's failure injection does, to test what a companion does
when the vehicle reports CRITICAL.
"""

from __future__ import annotations


class GcsFailsafe:
    def __init__(self, *, enabled: bool = False, timeout_s: float = 5.0) -> None:
        self.enabled = enabled
        """FS_GCS_ENABL (ArduPlane's default: 0, off)."""
        self.timeout_s = timeout_s
        """FS_GCS_TIMEOUT, s (ArduPlane's default: 5)."""
        self.forced = False
        """SIM_FAILSAFE: a failsafe triggered by hand (tests, failure injection)."""
        self.last_seen_s: float | None = None
        """Vehicle time the ground station was last seen, s (None: never)."""

    def seen(self, t_s: float) -> None:
        self.last_seen_s = t_s

    def triggered(self, t_s: float) -> bool:
        if self.forced:
            return True
        if not self.enabled or self.last_seen_s is None:
            return False
        return t_s - self.last_seen_s > self.timeout_s
