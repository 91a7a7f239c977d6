"""The in-process backend: the bridge's own control frame, stepped here without sockets.

    pwm -> OverrideSender (pymavlink encodes it) -> sim_bridge.frame.FrameCore.step
        (StickInputs -> SurfaceDisturbance -> JSBSim -> Realism.observe)
        -> the LOCAL_POSITION_NED and ATTITUDE fields, rounded to float32 as on the wire

``FrameCore`` is what ``sim_bridge.server.Bridge`` steps too (one core, two drivers),
and the stick leaves through the companion's ``OverrideSender``, so a seed and a stick
sequence give the same frames as the MAVLink backend, only without the two process hops. What the bridge does
besides (streams, parameters, missions, heartbeats, failsafes) has no effect on a
lockstep flight in MANUAL and is left out.
"""

from __future__ import annotations

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion.config import ONBOARD_COMPUTER_COMPID
from companion.link import OverrideSender
from flightmath.geo import GeoOrigin
from flightmath.tracks import Track
from sim_bridge import telemetry as tm
from sim_bridge.aircraft import AircraftConfig
from sim_bridge.config import BridgeConfig
from sim_bridge.counters import Rejects
from sim_bridge.frame import FrameCore, initial_condition
from sim_bridge.vehicle import VehicleState

from .backend import Telemetry


class _Discard:
    def write(self, _buf: bytes) -> None:
        pass


class _OverrideLoopback:
    """The connection ``OverrideSender`` writes to: pymavlink packs each override (header,
    sequence, CRC) as on a link and hands the message to the bridge's ``StickInputs``."""

    def __init__(self, deliver, *, gcs_sysid: int) -> None:
        self.mav = mavlink2.MAVLink(
            _Discard(), srcSystem=gcs_sysid, srcComponent=ONBOARD_COMPUTER_COMPID
        )
        self.mav.set_send_callback(deliver)
        self.target_system = 1
        self.target_component = mavlink2.MAV_COMP_ID_AUTOPILOT1


def _wire(values) -> tuple[float, ...]:
    """MAVLink float fields as they arrive: rounded to float32 (IEEE round-to-nearest)."""
    return tuple(np.asarray(values, dtype=np.float32).tolist())


class InProcessBackend:
    """One vehicle stepped in this process (module docstring)."""

    def __init__(
        self, cfg: BridgeConfig, aircraft: AircraftConfig, track: Track, origin: GeoOrigin
    ) -> None:
        ic, origin = initial_condition(cfg, track, origin)  # as the bridge with --mission
        self.core = FrameCore(cfg, aircraft, ic, origin, rejects=Rejects())
        self.vehicle, self.period_s = self.core.vehicle, self.core.period_s
        self.throttle_from_rc = cfg.throttle_from_rc
        # Channel 3 goes out as 65535 (leave as is): the vehicle keeps its trimmed throttle.
        link = _OverrideLoopback(self._on_override, gcs_sysid=cfg.gcs_sysid)
        self.sender = OverrideSender(link, throttle_pwm=None)
        self.reset(0)  # the bridge process's own first episode (--seed 0), for equal histories

    def _on_override(self, msg) -> None:
        self.core.inputs.on_rc_override(msg, self.core.t_s)

    def reset(self, seed: int) -> Telemetry:
        return self._telemetry(self.core.start_episode(seed))

    def step(self, pwm_1_2_4: tuple[int, int, int]) -> Telemetry:
        self.sender.send(pwm_1_2_4)
        return self._telemetry(self.core.step(throttle_from_rc=self.throttle_from_rc))

    def _telemetry(self, s: VehicleState) -> Telemetry:
        ms = int(round(self.core.t_s * 1000.0))
        p, a = tm.local_position_ned(s, ms), tm.attitude(s, ms)
        return Telemetry(
            time_boot_ms=ms,
            local_position_ned=_wire((p.x, p.y, p.z, p.vx, p.vy, p.vz)),
            attitude=_wire((a.roll, a.pitch, a.yaw, a.rollspeed, a.pitchspeed, a.yawspeed)),
            crashed=s.crashed,
        )

    def close(self) -> None:
        pass
