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
    randomise:            # optional: dynamics randomisation, a variant drawn per episode
      aileron: [0.8, 1.2]        # stick gain multipliers, uniform in [low, high]
      elevator: [0.85, 1.15]
      added_mass_kg: [-500, 800]

With ``randomise``, every episode (a bridge's start, each episode reset) flies its own
variant of the aircraft, drawn from the episode's seed (``draw_variant``): the same seed,
the same variant. The target of a transfer study must lie outside the ranges.

The stick -> ``fcs/*-cmd-norm`` signs are measured on the real models (see
``AxisSigns``): JSBSim's positive elevator and rudder commands are nose down
and nose left, so both are negated by default.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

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
class Randomisation:
    """Dynamics randomisation: ranges a variant is drawn from, uniformly, per episode.
    Each gain range multiplies the config's ``stick_gain``; the mass range adds to its
    ``added_mass_kg`` (the extra point mass changes the mass and, about the centre of
    gravity, the inertia)."""

    aileron: tuple[float, float] | None = None
    """Aileron control-effectiveness multiplier [low, high] (dimensionless)."""
    elevator: tuple[float, float] | None = None
    """Elevator control-effectiveness multiplier [low, high]."""
    rudder: tuple[float, float] | None = None
    """Rudder control-effectiveness multiplier [low, high]."""
    added_mass_kg: tuple[float, float] | None = None
    """Extra point mass [low, high], kg, added to the config's."""

    def __post_init__(self) -> None:
        for name in ("aileron", "elevator", "rudder", "added_mass_kg"):
            r = getattr(self, name)
            if r is None:
                continue
            if len(r) != 2 or not all(isinstance(v, (int, float)) for v in r) or r[0] > r[1]:
                raise ValueError(
                    f"randomise.{name}: a range [low, high] with low <= high, got {r!r}"
                )
            if name != "added_mass_kg" and not (0.0 < r[0] and r[1] <= 10.0):
                raise ValueError(f"randomise.{name}: gains in (0, 10], got {list(r)}")
            object.__setattr__(self, name, (float(r[0]), float(r[1])))

    @property
    def empty(self) -> bool:
        return all(
            getattr(self, n) is None for n in ("aileron", "elevator", "rudder", "added_mass_kg")
        )


#: Mixed into the episode seed so the variant's draws are their own stream, apart from the
#: realism noise, the jitter and the disturbance that the same seed also drives.
_VARIANT_STREAM = 0xA1C_F7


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
    randomise: Randomisation | None = None
    """Dynamics randomisation: a variant per episode drawn from its seed (``draw_variant``);
    null flies the config as it is."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.fuel_fraction <= 1.0:
            raise ValueError(f"fuel_fraction must be in [0, 1], got {self.fuel_fraction}")
        if self.throttle is not None and not 0.0 <= self.throttle <= 1.0:
            raise ValueError(f"throttle must be in [0, 1], got {self.throttle}")
        for k, v in self.properties.items():
            if not isinstance(k, str) or isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"properties: {k!r}: value must be a number, got {v!r}")


def draw_variant(aircraft: AircraftConfig, seed: int) -> AircraftConfig:
    """The variant an episode with ``seed`` flies: ``aircraft`` itself without
    ``randomise``, else a concrete config (``randomise`` None) whose gains and mass are
    drawn uniformly from the ranges, in the order aileron, elevator, rudder, mass; a range
    not given is not drawn. Deterministic in ``seed``."""
    r = aircraft.randomise
    if r is None or r.empty:
        return aircraft
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, _VARIANT_STREAM])
    g = aircraft.stick_gain
    gains = {}
    for axis in ("aileron", "elevator", "rudder"):
        span = getattr(r, axis)
        gains[axis] = getattr(g, axis) * (float(rng.uniform(*span)) if span else 1.0)
    mass = aircraft.added_mass_kg + (
        float(rng.uniform(*r.added_mass_kg)) if r.added_mass_kg else 0.0
    )
    return dataclasses.replace(
        aircraft,
        stick_gain=AxisGains(**gains),
        added_mass_kg=mass,
        randomise=None,
    )


def describe_variant(aircraft: AircraftConfig) -> str:
    """The drawn values of a variant, for logs: gains and added mass."""
    g = aircraft.stick_gain
    return (f"gains aileron {g.aileron:.3f}, elevator {g.elevator:.3f}, rudder {g.rudder:.3f}; "
            f"added mass {aircraft.added_mass_kg:.0f} kg")  # fmt: skip


def load_aircraft(name_or_path: str | Path) -> AircraftConfig:
    """An aircraft by name (configs/aircraft/NAME.yaml) or by YAML path."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = AIRCRAFT_DIR / f"{name_or_path}.yaml"
        if not p.exists():
            known = sorted(x.stem for x in AIRCRAFT_DIR.glob("*.yaml"))
            raise ConfigError(f"unknown aircraft {str(name_or_path)!r} (known: {', '.join(known)})")
    return load_config(AircraftConfig, p)
