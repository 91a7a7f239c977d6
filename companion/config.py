"""The companion's typed config (configs/companion/default.yaml).

Loaded with ``common.config.load_config``: unknown keys are rejected, and
every error names the file and the key. Units are in the field names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from common.config import from_dict, load_config
from common.plane_modes import PLANE_MODES
from flightmath.estimation import EstimatorConfig
from flightmath.throttle import AirspeedHoldConfig

#: configs/companion, next to this package.
CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs" / "companion"
DEFAULT_CONFIG = CONFIG_DIR / "default.yaml"
#: MAV_COMP_ID_ONBOARD_COMPUTER: the companion's own component id.
ONBOARD_COMPUTER_COMPID = 191


def _default_rates() -> dict:
    return {"ATTITUDE": 10.0, "LOCAL_POSITION_NED": 10.0, "RC_CHANNELS": 10.0}


@dataclass(frozen=True)
class LinkConfig:
    """Who we are on the link, what we ask the vehicle for, and when we give up."""

    source_system: int = 255
    """Our system id: the GCS id the vehicle accepts overrides from (MAV_GCS_SYSID)."""
    source_component: int = ONBOARD_COMPUTER_COMPID
    """Our component id (191 = MAV_COMP_ID_ONBOARD_COMPUTER)."""
    vehicle_system: int = 1
    """System id of the vehicle we fly."""
    heartbeat_wait_s: float = 15.0
    """How long to wait for the vehicle's first HEARTBEAT at start, s (wall clock)."""
    heartbeat_loss_s: float = 2.0
    """Vehicle HEARTBEAT silence after which channels are released and we exit 3, s."""
    stale_attitude_s: float = 0.5
    """ATTITUDE silence after which we stop commanding until it resumes, s."""
    gcs_heartbeat_period_s: float = 1.0
    """Period of our own HEARTBEAT, s."""
    rates_hz: dict = field(default_factory=_default_rates)
    """Messages we need and their rates, Hz (SET_MESSAGE_INTERVAL, else REQUEST_DATA_STREAM)."""
    rate_check_after_s: float = 3.0
    """Vehicle time after the first frame at which arrival rates are checked, s."""
    rate_tolerance: float = 0.8
    """Warn when a message arrives at less than this fraction of its requested rate."""
    command_ack_wait_s: float = 1.0
    """How long to wait for COMMAND_ACK of the rate requests, s."""
    mission_timeout_s: float = 15.0
    """Mission download timeout, s."""
    signing_key_file: str | None = None
    """MAVLink 2 signing key (32 raw bytes or 64 hex characters); null = unsigned."""

    def __post_init__(self) -> None:
        if not (1 <= self.source_system <= 255 and 0 <= self.source_component <= 255):
            raise ValueError(
                f"source_system/source_component must be 1..255/0..255, got "
                f"{self.source_system}/{self.source_component}"
            )
        for name in (
            "heartbeat_wait_s",
            "heartbeat_loss_s",
            "stale_attitude_s",
            "gcs_heartbeat_period_s",
            "mission_timeout_s",
        ):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name, hz in self.rates_hz.items():
            if isinstance(hz, bool) or not isinstance(hz, (int, float)) or hz <= 0:
                raise ValueError(f"rates_hz.{name} must be a rate > 0 Hz, got {hz!r}")
        if "ATTITUDE" not in self.rates_hz or "LOCAL_POSITION_NED" not in self.rates_hz:
            raise ValueError("rates_hz must include ATTITUDE and LOCAL_POSITION_NED")


@dataclass(frozen=True)
class EnvelopeConfig:
    """Envelope protection (docs/companion.md, "Envelope protection")."""

    protect: Literal["auto", "on", "off"] = "auto"
    """on: at the first breach, command ``recovery_mode``, release the sticks and exit 7;
    off: only count breaches; auto (default): on against a real-time vehicle, off against
    a lockstep simulation (the bridge's SIM_SPEEDUP 0: the evaluation), so that the
    metrics measure the policy, not the protection. Breaches are counted either way.
    YAML's unquoted on/off/true/false are accepted."""
    max_bank_deg: float = 85.0
    """|roll| beyond this is a breach, deg."""
    max_pitch_deg: float = 45.0
    """|pitch| beyond this is a breach, deg."""
    alt_band_m: float = 600.0
    """Farther than this from the track's mean waypoint altitude is a breach, m (the
    evaluation's altitude band)."""
    recovery_mode: str | None = "FBWA"
    """ArduPlane mode commanded at a protected breach (MAV_CMD_DO_SET_MODE); FBWA levels the
    wings with the sticks released. null: release only (the radio, or the vehicle's RC
    failsafe, takes over)."""

    def __post_init__(self) -> None:
        if self.protect not in ("auto", "on", "off"):
            raise ValueError(f"envelope.protect must be auto, on or off, got {self.protect!r}")
        for name, hi in (("max_bank_deg", 180.0), ("max_pitch_deg", 90.0)):
            v = getattr(self, name)
            if not 0.0 < v <= hi:
                raise ValueError(f"envelope.{name} must be in (0, {hi:g}], got {v}")
        if not self.alt_band_m > 0:
            raise ValueError(f"envelope.alt_band_m must be > 0, got {self.alt_band_m}")
        if self.recovery_mode is not None and self.recovery_mode not in PLANE_MODES.values():
            raise ValueError(
                f"envelope.recovery_mode {self.recovery_mode!r} is not an ArduPlane mode "
                f"({', '.join(sorted(PLANE_MODES.values()))})"
            )


@dataclass(frozen=True)
class HandbackConfig:
    """The mode handed back when the companion changed it (``--set-manual``) and then
    stops, for any reason but a failsafe the vehicle took itself, a mode change someone
    else made, or envelope protection (which commands its own ``recovery_mode``)."""

    mode: str = "found"
    """found: the mode the vehicle was in before MANUAL was commanded; an ArduPlane mode
    name (FBWA, RTL, ...): that mode; none: leave it in MANUAL (the radio's sticks)."""
    confirm_s: float = 3.0
    """How long to wait for a HEARTBEAT that shows the handed-back mode, s (wall clock)."""

    def __post_init__(self) -> None:
        if self.mode not in ("found", "none") and self.mode not in PLANE_MODES.values():
            raise ValueError(
                f"handback.mode {self.mode!r} is not found, none or an ArduPlane mode "
                f"({', '.join(sorted(PLANE_MODES.values()))})"
            )
        if not 0 < self.confirm_s <= 60:
            raise ValueError(f"handback.confirm_s must be in (0, 60], got {self.confirm_s}")


@dataclass(frozen=True)
class CompanionConfig:
    """Everything the companion process needs besides its command line."""

    link: LinkConfig = field(default_factory=LinkConfig)
    """MAVLink identity, rates and timeouts."""
    throttle: float | None = None
    """Constant throttle on channel 3, 0..1 (PWM 1000 + 1000 t); null sends 65535 so
    the vehicle keeps its own throttle (the bridge's trimmed constant; on ArduPlane in
    MANUAL, the radio's throttle)."""
    airspeed_hold: AirspeedHoldConfig = field(default_factory=AirspeedHoldConfig)
    """Hold ``target_m_s`` (VFR_HUD airspeed) with channel 3 (a PI controller,
    flightmath.throttle); off while the target is null. Excludes ``throttle``."""
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    """Kalman filter noise model (raise the sigmas when the bridge's GPS realism is on)."""
    progress_every_waypoints: int = 1
    """Log every n-th waypoint pass (1 = all)."""
    envelope: EnvelopeConfig = field(default_factory=EnvelopeConfig)
    """Bank, pitch and altitude limits and what happens beyond them."""
    handback: HandbackConfig = field(default_factory=HandbackConfig)
    """The flight mode restored when a companion that commanded MANUAL hands back."""

    def __post_init__(self) -> None:
        if self.throttle is not None and not 0.0 <= self.throttle <= 1.0:
            raise ValueError(f"throttle must be in [0, 1] or null, got {self.throttle}")
        if self.throttle is not None and self.airspeed_hold.enabled:
            raise ValueError(
                "throttle and airspeed_hold (target_m_s or from_vehicle) both set: choose one"
            )
        if self.progress_every_waypoints < 1:
            raise ValueError("progress_every_waypoints must be >= 1")


def load_companion_config(path: str | Path | None = None) -> CompanionConfig:
    """The config at ``path`` (default: configs/companion/default.yaml, or built-in defaults)."""
    if path is None:
        return (
            load_config(CompanionConfig, DEFAULT_CONFIG)
            if DEFAULT_CONFIG.exists()
            else (from_dict(CompanionConfig, {}))
        )
    return load_config(CompanionConfig, path)
