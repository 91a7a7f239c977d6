"""The vehicle's control frame: the one core every driver of the simulation steps.

    StickInputs (the pilot's last accepted command, expired after its timeout)
        -> SurfaceDisturbance -> Vehicle.step_raw (one control period of JSBSim)
        -> Realism.observe (sensor noise, wind) -> the state the vehicle reports

``Bridge`` (``server.py``, the MAVLink server) wraps it with the link, streams,
parameters, missions and failsafes; ``envs.inprocess`` (the Gymnasium backend) hands
it the stick directly. Both call ``start_episode`` and ``step`` and nothing else of the
physics, so a seed and a stick sequence give the same frames through either.
"""

from __future__ import annotations

import math

from flightmath.geo import GeoOrigin
from flightmath.tracks import Track

from .aircraft import AircraftConfig, draw_variant
from .config import BridgeConfig
from .counters import Rejects
from .disturbance import SurfaceDisturbance
from .inputs import StickInputs
from .jitter import jitter_initial
from .realism import Realism
from .vehicle import InitialCondition, Vehicle, VehicleState

_CENTRED = (0.0, 0.0, 0.0)


def initial_condition(
    cfg: BridgeConfig, track: Track | None, origin: GeoOrigin | None
) -> tuple[InitialCondition, GeoOrigin]:
    """The episode start and the local frame's origin: the config's start, or the track's
    first waypoint and heading when the config says so (the bridge's ``--mission``)."""
    ic = cfg.initial
    if track is None or origin is None:
        return ic, GeoOrigin(ic.lat_deg, ic.lon_deg)
    if cfg.initial_from_mission:
        lat, lon, alt = origin.to_geodetic(track.start_enu)
        heading_deg = math.degrees(track.start_heading_rad) % 360.0
        ic = InitialCondition(lat, lon, alt, ic.airspeed_kcas, heading_deg)
    return ic, origin


class FrameCore:
    """One simulated vehicle, stepped one control frame at a time (module docstring)."""

    def __init__(
        self,
        cfg: BridgeConfig,
        aircraft: AircraftConfig,
        ic: InitialCondition,
        origin: GeoOrigin,
        *,
        rejects: Rejects,
    ) -> None:
        self.cfg = cfg
        self.aircraft = aircraft
        """The configured aircraft; with ``randomise``, each episode's variant is
        ``vehicle.aircraft``."""
        self.default_ic = ic
        self.origin = origin
        self.vehicle = Vehicle(
            aircraft, ic, fdm_rate_hz=cfg.fdm_rate_hz, envelope=cfg.envelope, origin=origin
        )
        self.period_s = cfg.control_period_s
        self.steps_per_frame = self.vehicle.steps_for(self.period_s)
        self.inputs = StickInputs(
            rejects=rejects,
            gcs_sysid=cfg.gcs_sysid,
            timeout_s=cfg.rc_override_timeout_s,
            reversed_=cfg.reversed.as_tuple(),
        )
        self.realism = Realism(cfg.realism, self.period_s, origin)
        self.disturbance = SurfaceDisturbance(cfg.surface_disturbance, self.period_s)
        self.frame = 0

    @property
    def t_s(self) -> float:
        return self.frame * self.period_s

    def start_episode(self, seed: int, ic: InitialCondition | None = None) -> VehicleState:
        """Back to ``ic`` (default: the configured start) jittered by ``seed``, frame 0;
        the observed state there."""
        v = self.vehicle
        v.aircraft = draw_variant(self.aircraft, seed)  # itself unless it randomises
        v.reset(jitter_initial(ic or self.default_ic, self.cfg.initial_jitter, seed, self.origin))
        self.realism.reset(seed, v)  # noise seed, wind, turbulence
        self.disturbance.reset(seed)
        self.inputs.reset()
        self.frame = 0
        return self.realism.observe(v.state())

    def step(self, *, manual: bool = True, throttle_from_rc: bool = False) -> VehicleState:
        """Apply the inputs, fly one control period, the observed state after it. Only
        MANUAL (``manual``) passes the pilot's sticks: there is no autopilot to fly another
        mode, so they are centred there."""
        v, t_s, inputs = self.vehicle, self.t_s, self.inputs
        inputs.expire(t_s)
        if throttle_from_rc:
            thr = inputs.throttle()
            if thr is not None:
                v.set_throttle(thr)
        sticks = inputs.sticks() if manual else _CENTRED
        v.step_raw(self.disturbance.apply(sticks, t_s), self.steps_per_frame)
        self.frame += 1
        return self.realism.observe(v.state())
