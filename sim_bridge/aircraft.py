"""Aircraft configs (configs/aircraft/*.yaml): which JSBSim model, and modifiers.

A config names a JSBSim model from the jsbsim wheel's own aircraft folder and
optional modifiers, so a user can make a different FDM without code (the
transfer experiment, SPEC.md section 7)::

    name: f16
    jsbsim_model: f16
    stick_gain: {aileron: 1.0, elevator: 1.0, rudder: 1.0}
    added_mass_kg: 0.0
    fuel_fraction: 1.0
    fuel_freeze: true
    properties: {}

The stick -> ``fcs/*-cmd-norm`` signs are measured on the real models (see
``AxisSigns``): JSBSim's positive elevator and rudder commands are nose down
and nose left, so both are negated by default.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from common.config import load_config
from common.errors import ConfigError

#: configs/aircraft, next to this package.
AIRCRAFT_DIR = Path(__file__).resolve().parent.parent / "configs" / "aircraft"


@dataclass(frozen=True)
class AxisGains:
    """Control-effectiveness multipliers: the JSBSim command is gain * stick, clipped to [-1, 1]."""

    aileron: float = 1.0
    """Multiplier on the aileron stick (dimensionless)."""
    elevator: float = 1.0
    """Multiplier on the elevator stick (dimensionless)."""
    rudder: float = 1.0
    """Multiplier on the rudder stick (dimensionless)."""

    def __post_init__(self) -> None:
        for name in ("aileron", "elevator", "rudder"):
            v = getattr(self, name)
            if not (0.0 < v <= 10.0):
                raise ValueError(f"stick gain {name} must be in (0, 10], got {v}")


@dataclass(frozen=True)
class AxisSigns:
    """Sign from the project's stick (+ = roll right, stick back, yaw right) to JSBSim's command.

    Measured on f16 and f15 at 1524 m / 500 KCAS: +aileron-cmd-norm rolls right,
    +elevator-cmd-norm pitches nose down, +rudder-cmd-norm yaws nose left.
    """

    aileron: int = 1
    """+1 or -1."""
    elevator: int = -1
    """+1 or -1 (JSBSim negative elevator = nose up)."""
    rudder: int = -1
    """+1 or -1 (JSBSim negative rudder = nose right)."""

    def __post_init__(self) -> None:
        for name in ("aileron", "elevator", "rudder"):
            if getattr(self, name) not in (-1, 1):
                raise ValueError(f"axis sign {name} must be +1 or -1, got {getattr(self, name)}")


@dataclass(frozen=True)
class AircraftConfig:
    """One flyable aircraft: a JSBSim model plus documented modifiers."""

    name: str
    """Name used in logs, params and reports."""
    jsbsim_model: str
    """Model directory in the jsbsim wheel's aircraft folder (f16, f15, ...)."""
    description: str = ""
    """Free text."""
    stick_gain: AxisGains = field(default_factory=AxisGains)
    """Control-effectiveness multipliers per axis."""
    axis_sign: AxisSigns = field(default_factory=AxisSigns)
    """Stick -> JSBSim command signs (model convention, not user reversal)."""
    added_mass_kg: float = 0.0
    """Extra mass on the model's first point mass (the pilot station), kg; may be negative."""
    fuel_fraction: float = 1.0
    """Fraction of each tank's loaded fuel kept at start (0..1): a mass modifier."""
    fuel_freeze: bool = True
    """Do not burn fuel (JSBSim propulsion/fuel_freeze): constant mass, and long runs
    never flame out (the F-16 empties its tanks after about 2,400 s at trim throttle,
    the F-15 after about 2,100 s -- shorter than 9 laps of task 1)."""
    throttle: float | None = None
    """Constant throttle 0..1; null keeps the value the trim found."""
    properties: dict = field(default_factory=dict)
    """Extra JSBSim properties set after loading (name: number), for expert modifications."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.fuel_fraction <= 1.0:
            raise ValueError(f"fuel_fraction must be in [0, 1], got {self.fuel_fraction}")
        if self.throttle is not None and not 0.0 <= self.throttle <= 1.0:
            raise ValueError(f"throttle must be in [0, 1], got {self.throttle}")
        for k, v in self.properties.items():
            if not isinstance(k, str) or isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"properties: {k!r}: value must be a number, got {v!r}")


def load_aircraft(name_or_path: str | Path) -> AircraftConfig:
    """An aircraft by name (configs/aircraft/NAME.yaml) or by YAML path."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = AIRCRAFT_DIR / f"{name_or_path}.yaml"
        if not p.exists():
            known = sorted(x.stem for x in AIRCRAFT_DIR.glob("*.yaml"))
            raise ConfigError(f"unknown aircraft {str(name_or_path)!r} (known: {', '.join(known)})")
    return load_config(AircraftConfig, p)
