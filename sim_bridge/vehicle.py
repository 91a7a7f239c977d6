"""The in-process JSBSim vehicle: no networking, fixed-step, deterministic.

Usage::

    from sim_bridge.aircraft import load_aircraft
    from sim_bridge.vehicle import InitialCondition, Vehicle

    v = Vehicle(load_aircraft("f16"), InitialCondition(lat_deg=59.0, lon_deg=18.0))
    s = v.state()                     # VehicleState at t = 0 (trimmed, gear up)
    s = v.step([0.2, 0.0, 0.0], 0.1)  # u = [aileron, elevator, rudder] in [-1, 1] for 0.1 s
    s.enu_m, s.roll_rad, s.p_rad_s, s.crashed
    v.reset(seed_ic)                  # back to the (or a new) initial condition

Stick convention (SPEC.md section 2): +aileron rolls right, +elevator is stick
back (nose up), +rudder yaws right. The FDM runs ``fdm_rate_hz`` fixed steps;
``step(u, dt_s)`` runs round(dt_s * fdm_rate_hz) of them, so the flight depends
only on the stick sequence, never on wall-clock time. Local positions use
``flightmath.geo.GeoOrigin`` around (origin lat, lon, 0 m MSL): up = altitude MSL.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import jsbsim
import numpy as np

from common.errors import BcpilotError
from flightmath.geo import GeoOrigin

from .aircraft import AircraftConfig

FT_M = 0.3048
KT_M_S = 0.514444
LB_KG = 0.45359237


class VehicleError(BcpilotError):
    """The FDM could not be set up (model, trim) -- the message names the condition."""


@dataclass(frozen=True)
class InitialCondition:
    """Where and how an episode starts (trimmed, engine running, gear up)."""

    lat_deg: float = 59.0
    """Start latitude, degrees."""
    lon_deg: float = 18.0
    """Start longitude, degrees."""
    alt_m: float = 1524.0
    """Start altitude, m MSL (5000 ft)."""
    airspeed_kcas: float = 500.0
    """Calibrated airspeed, knots (below the F-16 model's ~550 KCAS oscillation)."""
    heading_deg: float = 0.0
    """True heading, degrees from north towards east."""

    def __post_init__(self) -> None:
        if not -90.0 <= self.lat_deg <= 90.0:
            raise ValueError(f"lat_deg must be in [-90, 90], got {self.lat_deg}")
        if not -180.0 <= self.lon_deg <= 180.0:
            raise ValueError(f"lon_deg must be in [-180, 180], got {self.lon_deg}")
        if not 0.0 < self.alt_m < 20000.0:
            raise ValueError(f"alt_m must be in (0, 20000), got {self.alt_m}")
        if not 100.0 <= self.airspeed_kcas <= 800.0:
            raise ValueError(f"airspeed_kcas must be in [100, 800], got {self.airspeed_kcas}")

    def describe(self) -> str:
        return (
            f"lat {self.lat_deg:.5f} deg, lon {self.lon_deg:.5f} deg, alt {self.alt_m:g} m, "
            f"{self.airspeed_kcas:g} KCAS, heading {self.heading_deg:g} deg"
        )


@dataclass(frozen=True)
class Envelope:
    """Limits beyond which the episode is over (crash / out of envelope)."""

    floor_m: float = 30.0
    """Minimum height above ground, m; below it counts as a crash."""
    ceiling_m: float = 20000.0
    """Maximum altitude MSL, m."""


@dataclass(frozen=True)
class VehicleState:
    """A snapshot of the vehicle (SI units, local frame x east, y north, z up)."""

    t_s: float
    """Simulation time since the episode start, s."""
    lat_deg: float
    lon_deg: float
    alt_m: float
    """Altitude MSL, m."""
    alt_agl_m: float
    """Height above ground, m."""
    enu_m: np.ndarray
    """Local position (east, north, up), m, relative to (origin, 0 m MSL)."""
    vel_enu_m_s: np.ndarray
    """Velocity (east, north, up), m/s."""
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    """Heading in [-pi, pi), from north towards east."""
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    """Body rates (roll, pitch, yaw), rad/s."""
    airspeed_m_s: float
    """Calibrated airspeed, m/s."""
    tas_m_s: float
    """True airspeed, m/s."""
    throttle: float
    """Throttle command 0..1."""
    u: tuple[float, float, float]
    """Stick applied during the last step (aileron, elevator, rudder), project convention."""
    crashed: str | None
    """None while flying, else the reason (ground contact, below floor, non-finite state...)."""


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """JSBSim prints its banner on C++ stdout; keep the process's stdout clean."""
    try:
        fd = os.dup(1)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)


class Vehicle:
    """One JSBSim aircraft, trimmed at an initial condition, stepped at a fixed rate."""

    def __init__(
        self,
        aircraft: AircraftConfig,
        ic: InitialCondition | None = None,
        *,
        fdm_rate_hz: float = 120.0,
        envelope: Envelope | None = None,
        origin: GeoOrigin | None = None,
    ) -> None:
        if not 10.0 <= fdm_rate_hz <= 2000.0:
            raise VehicleError(f"fdm_rate_hz must be in [10, 2000], got {fdm_rate_hz}")
        self.aircraft = aircraft
        self.ic = ic or InitialCondition()
        self.fdm_rate_hz = float(fdm_rate_hz)
        self.envelope = envelope or Envelope()
        self.origin = origin or GeoOrigin(self.ic.lat_deg, self.ic.lon_deg)
        with _quiet_stdout():
            self.fdm = jsbsim.FGFDMExec(None)
            self.fdm.set_debug_level(0)
            if not self.fdm.load_model(aircraft.jsbsim_model):
                raise VehicleError(
                    f"aircraft {aircraft.name!r}: JSBSim model {aircraft.jsbsim_model!r} "
                    "did not load"
                )
        self.fdm.set_dt(1.0 / self.fdm_rate_hz)
        pm = self.fdm.get_property_manager()
        self._node = {}
        for key in _READ_PROPS + _WRITE_PROPS:
            if not pm.hasNode(key):
                raise VehicleError(f"aircraft {aircraft.name!r}: JSBSim has no property {key!r}")
            self._node[key] = pm.get_node(key)
        self._get = {k: n.get_double_value for k, n in self._node.items()}
        # by node, in the order state() and _check_crash() use them: one bound call each
        self._state_reads = tuple(self._get[k] for k in _STATE_PROPS)
        self._crash_reads = tuple(self._get[k] for k in _CRASH_PROPS)
        self._stick_set = tuple(
            self._node[f"fcs/{axis}-cmd-norm"].set_double_value
            for axis in ("aileron", "elevator", "rudder")
        )
        self._fuel0 = self._tank_contents()
        self._mass0_lbs = self._pointmass_lbs()
        self.u = (0.0, 0.0, 0.0)
        self.crashed: str | None = None
        self.throttle = 0.0
        self.wind_ne_m_s = (0.0, 0.0)
        self._t0_s = 0.0
        self.reset(self.ic)

    # -- episode ------------------------------------------------------------
    def reset(self, ic: InitialCondition | None = None) -> VehicleState:
        """Back to ``ic`` (default: the current one): trimmed, engine on, gear up, t = 0."""
        if ic is not None:
            self.ic = ic
        a, f, ic = self.aircraft, self.fdm, self.ic
        for k, v in a.properties.items():
            f[k] = float(v)
        f["propulsion/fuel_freeze"] = 1.0 if a.fuel_freeze else 0.0
        for i, lbs in enumerate(self._fuel0):
            f[f"propulsion/tank[{i}]/contents-lbs"] = lbs * a.fuel_fraction
        if self._mass0_lbs is not None:
            f["inertia/pointmass-weight-lbs[0]"] = self._mass0_lbs + a.added_mass_kg / LB_KG
        f["ic/lat-geod-deg"] = ic.lat_deg
        f["ic/long-gc-deg"] = ic.lon_deg
        f["ic/h-sl-ft"] = ic.alt_m / FT_M
        f["ic/vc-kts"] = ic.airspeed_kcas
        f["ic/psi-true-deg"] = ic.heading_deg
        f["ic/phi-deg"] = 0.0
        f["ic/theta-deg"] = 0.0
        for cmd in ("aileron", "elevator", "rudder"):
            f[f"fcs/{cmd}-cmd-norm"] = 0.0
        f["propulsion/set-running"] = -1
        f["gear/gear-cmd-norm"] = 0.0
        with _quiet_stdout():
            ok = f.run_ic()
        if not ok:
            raise VehicleError(f"aircraft {a.name!r}: JSBSim run_ic failed at {ic.describe()}")
        f["gear/gear-cmd-norm"] = 0.0
        try:
            with _quiet_stdout():
                f.do_trim(1)
        except Exception as exc:  # jsbsim.TrimFailureError and friends
            raise VehicleError(
                f"aircraft {a.name!r}: full trim failed at {ic.describe()} "
                f"(gear up, engine running): {exc}"
            ) from exc
        if a.throttle is not None:
            f["fcs/throttle-cmd-norm"] = a.throttle
        self.throttle = float(f["fcs/throttle-cmd-norm"])
        self._t0_s = float(f["simulation/sim-time-sec"])
        self.u = (0.0, 0.0, 0.0)
        self.crashed = None
        self._set_sticks(self.u)
        # the trim is done in still air (JSBSim cannot fully trim in a crosswind at a
        # fixed heading); a set wind then acts from t = 0, like a gust front
        self.set_wind(*self.wind_ne_m_s)
        return self.state()

    # -- stepping -----------------------------------------------------------
    def steps_for(self, dt_s: float) -> int:
        """Number of fixed FDM steps in ``dt_s`` (at least 1)."""
        return max(1, int(round(dt_s * self.fdm_rate_hz)))

    def step(self, u: Sequence[float], dt_s: float) -> VehicleState:
        """Hold stick ``u`` (clipped to [-1, 1]; NaN -> 0) for ``dt_s``; a crashed vehicle does not move."""
        self.step_raw(u, self.steps_for(dt_s))
        return self.state()

    def step_raw(self, u: Sequence[float], n_steps: int) -> None:
        """As ``step`` but without building a snapshot (the server's lean path)."""
        if self.crashed is not None:
            return
        if len(u) < 3:
            raise ValueError(f"u must have 3 values (aileron, elevator, rudder), got {u!r}")
        clean = (_clip_stick(u[0]), _clip_stick(u[1]), _clip_stick(u[2]))
        self.u = clean
        self._set_sticks(clean)
        run = self.fdm.run
        agl = self._get["position/h-agl-ft"]
        floor_ft = self.envelope.floor_m / FT_M
        for _ in range(n_steps):
            run()
            if not agl() > floor_ft:  # catches NaN too
                break
        self.crashed = self._check_crash()

    def set_throttle(self, throttle: float) -> None:
        """Constant throttle 0..1 (clamped)."""
        self.throttle = min(1.0, max(0.0, float(throttle)))
        self._node["fcs/throttle-cmd-norm"].set_double_value(self.throttle)

    def set_wind(self, north_m_s: float, east_m_s: float) -> None:
        """Steady wind velocity (towards north, east), m/s: now and after every reset."""
        self.wind_ne_m_s = (float(north_m_s), float(east_m_s))
        self.fdm["atmosphere/wind-north-fps"] = north_m_s / FT_M
        self.fdm["atmosphere/wind-east-fps"] = east_m_s / FT_M

    def set_property(self, name: str, value: float) -> None:
        """Set any JSBSim property (realism: wind, turbulence)."""
        self.fdm[name] = float(value)

    @property
    def t_s(self) -> float:
        return self._get["simulation/sim-time-sec"]() - self._t0_s

    # -- state --------------------------------------------------------------
    def state(self) -> VehicleState:
        t, lat, lon, h_sl, agl, vn, ve, vd, phi, theta, psi, p, q, r, vc, vt = [
            g() for g in self._state_reads
        ]
        alt = h_sl * FT_M
        yaw = (psi + math.pi) % (2.0 * math.pi) - math.pi
        return VehicleState(
            t_s=t - self._t0_s,
            lat_deg=lat,
            lon_deg=lon,
            alt_m=alt,
            alt_agl_m=agl * FT_M,
            enu_m=self.origin.to_local(lat, lon, alt),
            vel_enu_m_s=np.array([ve * FT_M, vn * FT_M, -vd * FT_M]),
            roll_rad=phi,
            pitch_rad=theta,
            yaw_rad=yaw,
            p_rad_s=p,
            q_rad_s=q,
            r_rad_s=r,
            airspeed_m_s=vc * KT_M_S,
            tas_m_s=vt * KT_M_S,
            throttle=self.throttle,
            u=self.u,
            crashed=self.crashed,
        )

    # -- internals ----------------------------------------------------------
    def _set_sticks(self, u: tuple[float, float, float]) -> None:
        gain, sign = self.aircraft.stick_gain, self.aircraft.axis_sign
        set_a, set_e, set_r = self._stick_set
        set_a(min(1.0, max(-1.0, sign.aileron * gain.aileron * u[0])))
        set_e(min(1.0, max(-1.0, sign.elevator * gain.elevator * u[1])))
        set_r(min(1.0, max(-1.0, sign.rudder * gain.rudder * u[2])))

    def _check_crash(self) -> str | None:
        agl_ft, phi, vt, lat, wow, h_sl = [g() for g in self._crash_reads]
        agl_m = agl_ft * FT_M
        isfinite = math.isfinite
        if not (isfinite(agl_m) and isfinite(phi) and isfinite(vt) and isfinite(lat)):
            return "non-finite FDM state"
        if wow > 0.5:
            return "ground contact"
        if agl_m < self.envelope.floor_m:
            return f"below the {self.envelope.floor_m:g} m floor (height {agl_m:.1f} m)"
        if h_sl * FT_M > self.envelope.ceiling_m:
            return f"above the {self.envelope.ceiling_m:g} m ceiling"
        return None

    def _tank_contents(self) -> list[float]:
        pm, out = self.fdm.get_property_manager(), []
        while pm.hasNode(f"propulsion/tank[{len(out)}]/contents-lbs"):
            out.append(float(self.fdm[f"propulsion/tank[{len(out)}]/contents-lbs"]))
        return out

    def _pointmass_lbs(self) -> float | None:
        pm = self.fdm.get_property_manager()
        if pm.hasNode("inertia/pointmass-weight-lbs[0]"):
            return float(self.fdm["inertia/pointmass-weight-lbs[0]"])
        r = self.aircraft.randomise
        if self.aircraft.added_mass_kg != 0.0 or (r is not None and r.added_mass_kg is not None):
            raise VehicleError(
                f"aircraft {self.aircraft.name!r}: added_mass_kg needs a point mass in "
                f"JSBSim model {self.aircraft.jsbsim_model!r}, which has none"
            )
        return None


_READ_PROPS = (
    "simulation/sim-time-sec",
    "position/lat-geod-deg",
    "position/long-gc-deg",
    "position/h-sl-ft",
    "position/h-agl-ft",
    "velocities/v-north-fps",
    "velocities/v-east-fps",
    "velocities/v-down-fps",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
    "velocities/r-rad_sec",
    "velocities/vc-kts",
    "velocities/vtrue-kts",
    "gear/wow",
)
#: state()'s reads, in its unpacking order
_STATE_PROPS = (
    "simulation/sim-time-sec",
    "position/lat-geod-deg",
    "position/long-gc-deg",
    "position/h-sl-ft",
    "position/h-agl-ft",
    "velocities/v-north-fps",
    "velocities/v-east-fps",
    "velocities/v-down-fps",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
    "velocities/r-rad_sec",
    "velocities/vc-kts",
    "velocities/vtrue-kts",
)
_CRASH_PROPS = (
    "position/h-agl-ft",
    "attitude/phi-rad",
    "velocities/vtrue-kts",
    "position/lat-geod-deg",
    "gear/wow",
    "position/h-sl-ft",
)


def _clip_stick(x) -> float:
    """One stick value clipped to [-1, 1]; NaN and infinities -> 0."""
    return min(1.0, max(-1.0, float(x))) if math.isfinite(x) else 0.0


_WRITE_PROPS = (
    "fcs/aileron-cmd-norm",
    "fcs/elevator-cmd-norm",
    "fcs/rudder-cmd-norm",
    "fcs/throttle-cmd-norm",
)
