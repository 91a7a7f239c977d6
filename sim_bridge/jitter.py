"""Seeded initial-condition jitter: runs that differ only by seed start differently.

The paper's runs differed through a human in a real-time loop; ours differ
through a seeded perturbation of where and how the episode starts (and, when
enabled, sensor noise). All zero by default, so a plain bridge starts exactly
on the configured initial condition.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from flightmath.geo import GeoOrigin

from .vehicle import InitialCondition


@dataclass(frozen=True)
class InitialJitter:
    """Standard deviations of the Gaussian start perturbation (0 = off)."""

    position_m: float = 0.0
    """Horizontal position, per axis (east, north), m."""
    alt_m: float = 0.0
    """Altitude, m."""
    heading_deg: float = 0.0
    """Heading, degrees."""
    airspeed_kcas: float = 0.0
    """Calibrated airspeed, knots."""
    back_m: float = 0.0
    """Start up to this much farther back along the initial heading (uniform in [0, back_m]):
    farther from the first waypoint than the track's leg, m."""
    alt_limit_m: float = 0.0
    """Clip the altitude offset to +-alt_limit_m (0 = no clip), m: keeps every start inside
    the evaluation's altitude band (600 m), where a flight that starts outside ends at once."""

    def __post_init__(self) -> None:
        for name in ("position_m", "alt_m", "heading_deg", "airspeed_kcas", "back_m",
                     "alt_limit_m"):  # fmt: skip
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"initial_jitter.{name} must be >= 0, got {v}")

    @property
    def enabled(self) -> bool:
        return any((self.position_m, self.alt_m, self.heading_deg, self.airspeed_kcas, self.back_m))


def jitter_initial(
    ic: InitialCondition, jitter: InitialJitter, seed: int, origin: GeoOrigin
) -> InitialCondition:
    """``ic`` perturbed by ``jitter`` with a generator seeded by ``seed`` (same seed, same start)."""
    if not jitter.enabled:
        return ic
    rng = np.random.default_rng([seed, 0x1C])  # stream apart from the realism noise
    d_east, d_north, d_alt, d_hdg, d_kcas = rng.standard_normal(5)
    enu = origin.to_local(ic.lat_deg, ic.lon_deg, ic.alt_m)
    dz = d_alt * jitter.alt_m
    if jitter.alt_limit_m > 0:
        dz = float(np.clip(dz, -jitter.alt_limit_m, jitter.alt_limit_m))
    enu = enu + np.array([d_east * jitter.position_m, d_north * jitter.position_m, dz])
    if jitter.back_m > 0:  # drawn last: the other draws of a seed stay as they were
        back = rng.uniform(0.0, jitter.back_m)
        hdg = math.radians(ic.heading_deg)
        enu = enu - back * np.array([math.sin(hdg), math.cos(hdg), 0.0])
    lat, lon, alt = origin.to_geodetic(enu)
    return replace(
        ic,
        lat_deg=lat,
        lon_deg=lon,
        alt_m=alt,
        heading_deg=(ic.heading_deg + d_hdg * jitter.heading_deg) % 360.0,
        airspeed_kcas=ic.airspeed_kcas + d_kcas * jitter.airspeed_kcas,
    )
