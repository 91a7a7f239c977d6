"""The bridge's typed config (configs/bridge/*.yaml); unknown keys are rejected.

Every key has a default, so an empty file (or none) is a working bridge: F-16
at 1524 m / 500 KCAS, 120 Hz FDM, 10 Hz control frames, ArduPilot defaults
for override timeout (3 s) and GCS id (255), realism off.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .disturbance import SurfaceDisturbanceConfig
from .jitter import InitialJitter
from .vehicle import Envelope, InitialCondition


@dataclass(frozen=True)
class StreamRates:
    """Default stream rates, Hz (0 = off). Rates above the frame rate run at the frame rate."""

    ATTITUDE: float = 10.0
    """EXTRA1 group."""
    GLOBAL_POSITION_INT: float = 10.0
    """POSITION group."""
    LOCAL_POSITION_NED: float = 10.0
    """POSITION group; relative to home = track origin at 0 m MSL."""
    RC_CHANNELS: float = 10.0
    """RC_CHAN group: the sticks applied."""
    SERVO_OUTPUT_RAW: float = 1.0
    """RC_CHAN group."""
    VFR_HUD: float = 4.0
    """EXTRA2 group."""
    SYS_STATUS: float = 1.0
    """EXT_STAT group (error counters in errors_count1..4)."""
    SYSTEM_TIME: float = 1.0
    """EXTRA3 group."""

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)

    def __post_init__(self) -> None:
        for k, v in self.__dict__.items():
            if v < 0:
                raise ValueError(f"{k}: rate must be >= 0 Hz, got {v}")


@dataclass(frozen=True)
class RealismConfig:
    """Sensor and environment imperfections, all off by default, seeded by --seed."""

    attitude_noise_rad: float = 0.0
    """1-sigma white noise on reported roll, pitch, yaw, rad."""
    rate_noise_rad_s: float = 0.0
    """1-sigma white noise on reported body rates, rad/s."""
    position_noise_m: float = 0.0
    """1-sigma noise per axis on each GPS position fix, m."""
    gps_rate_hz: float = 0.0
    """GPS fix rate, Hz; position messages hold the last fix (0 = every frame)."""
    gps_latency_s: float = 0.0
    """Age of the GPS fix when it is reported, s."""
    telemetry_latency_s: float = 0.0
    """Every stream reports the state this long ago (rounded to whole frames), s."""
    wind_speed_m_s: float = 0.0
    """Steady wind speed, m/s (JSBSim atmosphere/wind-*)."""
    wind_from_deg: float = 0.0
    """Direction the wind blows from, degrees from north."""
    turbulence_severity: int = 0
    """JSBSim Milspec turbulence severity 0 (off) .. 7."""
    turbulence_wind_20ft_m_s: float = 15.0
    """Milspec reference wind speed at 20 ft AGL, m/s (used when severity > 0)."""

    def __post_init__(self) -> None:
        for k in (
            "attitude_noise_rad",
            "rate_noise_rad_s",
            "position_noise_m",
            "gps_rate_hz",
            "gps_latency_s",
            "telemetry_latency_s",
            "wind_speed_m_s",
            "turbulence_wind_20ft_m_s",
        ):
            if getattr(self, k) < 0:
                raise ValueError(f"{k} must be >= 0, got {getattr(self, k)}")
        if not 0 <= self.turbulence_severity <= 7:
            raise ValueError(f"turbulence_severity must be 0..7, got {self.turbulence_severity}")

    @property
    def enabled(self) -> bool:
        return any(
            getattr(self, k) > 0
            for k in (
                "attitude_noise_rad",
                "rate_noise_rad_s",
                "position_noise_m",
                "gps_rate_hz",
                "gps_latency_s",
                "telemetry_latency_s",
            )
        )


@dataclass(frozen=True)
class Reversed:
    """RCn_REVERSED: reverse a channel's PWM -> stick mapping, as on real vehicles."""

    aileron: bool = False
    """Channel 1."""
    elevator: bool = False
    """Channel 2."""
    throttle: bool = False
    """Channel 3."""
    rudder: bool = False
    """Channel 4."""

    def as_tuple(self) -> tuple[bool, bool, bool, bool]:
        return (self.aileron, self.elevator, self.throttle, self.rudder)


@dataclass(frozen=True)
class AutopilotParams:
    """ArduPlane's airspeed and throttle parameters, served as a real vehicle serves them
    (a companion's ``airspeed_hold.from_vehicle`` fits its hold to them). Null: not
    served, like a vehicle that does not have them. The bridge flies only MANUAL, so they
    describe the airframe; they change nothing in the simulation."""

    airspeed_cruise_m_s: float | None = None
    """AIRSPEED_CRUISE, m/s (ArduPlane 4.5+; older firmware: TRIM_ARSPD_CM)."""
    airspeed_min_m_s: float | None = None
    """AIRSPEED_MIN, m/s (older: ARSPD_FBW_MIN)."""
    airspeed_max_m_s: float | None = None
    """AIRSPEED_MAX, m/s (older: ARSPD_FBW_MAX)."""
    trim_throttle_pct: float | None = None
    """TRIM_THROTTLE, percent."""
    thr_min_pct: float | None = None
    """THR_MIN, percent."""
    thr_max_pct: float | None = None
    """THR_MAX, percent."""

    def __post_init__(self) -> None:
        for name in ("airspeed_cruise_m_s", "airspeed_min_m_s", "airspeed_max_m_s"):
            v = getattr(self, name)
            if v is not None and not 0 < v < 400:
                raise ValueError(f"autopilot.{name} must be in (0, 400) m/s or null, got {v}")
        for name in ("trim_throttle_pct", "thr_min_pct", "thr_max_pct"):
            v = getattr(self, name)
            if v is not None and not -100 <= v <= 100:
                raise ValueError(f"autopilot.{name} must be in [-100, 100] % or null, got {v}")

    def served(self) -> dict[str, float]:
        """ArduPilot name -> value, for the parameters that are set."""
        names = {"airspeed_cruise_m_s": "AIRSPEED_CRUISE", "airspeed_min_m_s": "AIRSPEED_MIN",
                 "airspeed_max_m_s": "AIRSPEED_MAX", "trim_throttle_pct": "TRIM_THROTTLE",
                 "thr_min_pct": "THR_MIN", "thr_max_pct": "THR_MAX"}  # fmt: skip
        return {
            n: float(getattr(self, k)) for k, n in names.items() if getattr(self, k) is not None
        }


@dataclass(frozen=True)
class BridgeConfig:
    """Everything the bridge process needs besides the CLI's addresses."""

    aircraft: str = "f16"
    """Aircraft name (configs/aircraft/NAME.yaml) or a YAML path; --aircraft overrides."""
    initial: InitialCondition = field(default_factory=InitialCondition)
    """Initial condition; with --mission, position and heading come from the track."""
    initial_from_mission: bool = True
    """With --mission, start at the track's start point heading for its first waypoint."""
    initial_jitter: InitialJitter = field(default_factory=InitialJitter)
    """Seeded start perturbation (std devs; all 0 = start exactly on the initial condition)."""
    envelope: Envelope = field(default_factory=Envelope)
    """Crash / out-of-envelope limits."""
    fdm_rate_hz: float = 120.0
    """JSBSim fixed step rate, Hz."""
    control_period_s: float = 0.1
    """One control frame (telemetry publish + stick sample), s of simulation time."""
    rc_override_timeout_s: float = 3.0
    """RC_OVERRIDE_TIME: an override lapses this long after its last update, s (-1: never)."""
    gcs_sysid: int = 255
    """MAV_GCS_SYSID: the only system whose overrides and MANUAL_CONTROL are obeyed."""
    reversed: Reversed = field(default_factory=Reversed)
    """Per-channel reversal (RCn_REVERSED)."""
    throttle_from_rc: bool = False
    """Obey channel 3 / MANUAL_CONTROL z; false keeps the constant (trimmed) throttle."""
    initial_mode: int = 0
    """ArduPlane mode number the vehicle starts in (ArduPlane's INITIAL_MODE; 0 MANUAL).
    The bridge flies only MANUAL: in any other mode it reports that mode and centres the
    sticks (docs/sim_bridge.md, "Flight modes")."""
    autopilot: AutopilotParams = field(default_factory=AutopilotParams)
    """Airspeed and throttle parameters to serve (none by default)."""
    lockstep_timeout_s: float = 2.0
    """Lockstep: wall-clock wait for the pilot's command before continuing on the last sticks, s."""
    streams: StreamRates = field(default_factory=StreamRates)
    """Default stream rates."""
    realism: RealismConfig = field(default_factory=RealismConfig)
    """Noise, latency, wind (off by default)."""
    surface_disturbance: SurfaceDisturbanceConfig = field(default_factory=SurfaceDisturbanceConfig)
    """Seeded pulses added to the pilot's sticks before the FDM (off by default; DART
    demonstrations: RC_CHANNELS stays the pilot's input, SERVO_OUTPUT_RAW the surfaces)."""
    signing_key_file: str | None = None
    """MAVLink 2 signing key file (32 raw bytes or 64 hex chars); null = no signing."""
    peer_timeout_s: float = 30.0
    """Stop streaming to a peer silent for this long (wall clock), s."""
    status_interval_s: float = 5.0
    """Minimum wall-clock interval between STATUSTEXT reports of new rejects, s."""

    def __post_init__(self) -> None:
        if not 0.001 <= self.control_period_s <= 1.0:
            raise ValueError(f"control_period_s must be in [0.001, 1], got {self.control_period_s}")
        steps = self.control_period_s * self.fdm_rate_hz
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise ValueError(
                f"control_period_s ({self.control_period_s}) must be a whole number of FDM "
                f"steps at fdm_rate_hz {self.fdm_rate_hz}"
            )
        if not (self.rc_override_timeout_s == -1 or 0 < self.rc_override_timeout_s <= 120):
            raise ValueError(
                f"rc_override_timeout_s must be -1 or in (0, 120], got {self.rc_override_timeout_s}"
            )
        if not 1 <= self.gcs_sysid <= 255:
            raise ValueError(f"gcs_sysid must be 1..255, got {self.gcs_sysid}")
        if not 0.01 <= self.lockstep_timeout_s <= 600:
            raise ValueError(
                f"lockstep_timeout_s must be in [0.01, 600], got {self.lockstep_timeout_s}"
            )
