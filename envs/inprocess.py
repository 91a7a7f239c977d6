"""The in-process backend: the bridge's control frame composed here, without sockets.

    pwm -> OverrideSender (pymavlink encodes it) -> StickInputs -> SurfaceDisturbance
        -> Vehicle.step_raw (one control period of JSBSim) -> Realism.observe
        -> the LOCAL_POSITION_NED and ATTITUDE fields, rounded to float32 as on the wire

The parts are the bridge's own (``sim_bridge.server.Bridge.advance`` and
``_start_episode`` compose the same ones in the same order), and the stick leaves
through the companion's ``OverrideSender``, so a seed and a stick sequence give the same
frames as the MAVLink backend, only without the two process hops. What the bridge does
besides (streams, parameters, missions, heartbeats, failsafes) has no effect on a
lockstep flight in MANUAL and is left out.
"""

from __future__ import annotations

import math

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
from sim_bridge.disturbance import SurfaceDisturbance
from sim_bridge.inputs import StickInputs
from sim_bridge.jitter import jitter_initial
from sim_bridge.realism import Realism
from sim_bridge.vehicle import InitialCondition, Vehicle, VehicleState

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
        ic = cfg.initial
        if cfg.initial_from_mission:  # as the bridge started with --mission
            lat, lon, alt = origin.to_geodetic(track.start_enu)
            heading_deg = math.degrees(track.start_heading_rad) % 360.0
            ic = InitialCondition(lat, lon, alt, ic.airspeed_kcas, heading_deg)
        self.default_ic, self.origin, self.jitter = ic, origin, cfg.initial_jitter
        self.vehicle = Vehicle(
            aircraft, ic, fdm_rate_hz=cfg.fdm_rate_hz, envelope=cfg.envelope, origin=origin
        )
        self.period_s = cfg.control_period_s
        self.steps_per_frame = self.vehicle.steps_for(self.period_s)
        self.realism = Realism(cfg.realism, self.period_s, origin)
        self.disturbance = SurfaceDisturbance(cfg.surface_disturbance, self.period_s)
        self.inputs = StickInputs(rejects=Rejects(), gcs_sysid=cfg.gcs_sysid,
                                  timeout_s=cfg.rc_override_timeout_s,
                                  reversed_=cfg.reversed.as_tuple())  # fmt: skip
        # Channel 3 goes out as 65535 (leave as is): the vehicle keeps its trimmed throttle
        # whether or not the config obeys RC throttle, so throttle_from_rc changes nothing.
        link = _OverrideLoopback(self._on_override, gcs_sysid=cfg.gcs_sysid)
        self.sender = OverrideSender(link, throttle_pwm=None)
        self.frame = 0
        self.reset(0)  # the bridge process's own first episode (--seed 0), for equal histories

    def _on_override(self, msg) -> None:
        self.inputs.on_rc_override(msg, self.frame * self.period_s)

    def reset(self, seed: int) -> Telemetry:
        v = self.vehicle
        v.reset(jitter_initial(self.default_ic, self.jitter, seed, self.origin))
        self.realism.reset(seed, v)
        self.disturbance.reset(seed)
        self.inputs.reset()
        self.frame = 0
        return self._telemetry(self.realism.observe(v.state()))

    def step(self, pwm_1_2_4: tuple[int, int, int]) -> Telemetry:
        t_s = self.frame * self.period_s
        self.sender.send(pwm_1_2_4)
        self.inputs.expire(t_s)
        sticks = self.disturbance.apply(self.inputs.sticks(), t_s)
        self.vehicle.step_raw(sticks, self.steps_per_frame)
        self.frame += 1
        return self._telemetry(self.realism.observe(self.vehicle.state()))

    def _telemetry(self, s: VehicleState) -> Telemetry:
        ms = int(round(self.frame * self.period_s * 1000.0))
        p, a = tm.local_position_ned(s, ms), tm.attitude(s, ms)
        return Telemetry(
            time_boot_ms=ms,
            local_position_ned=_wire((p.x, p.y, p.z, p.vx, p.vy, p.vz)),
            attitude=_wire((a.roll, a.pitch, a.yaw, a.rollspeed, a.pitchspeed, a.yawspeed)),
            crashed=s.crashed,
        )

    def close(self) -> None:
        pass
