"""Track files (configs/tracks/*.yaml): the paper's parameters, not coordinates.

Example (task 1)::

    name: task1
    origin: {lat_deg: 59.0, lon_deg: 18.0}
    generator: polygon
    polygon: {n_sides: 5, leg_m: 15000.0, turn_deg: 72.0, alt_m: 1524.0, clockwise: true}
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from flightmath.geo import GeoOrigin
from flightmath.tracks import Track, TrackError, polygon_track, random_turns_track, zigzag_track

from .config import from_dict, read_yaml
from .errors import ConfigError


@dataclass(frozen=True)
class OriginConfig:
    lat_deg: float = 59.0
    """Latitude of the local frame's origin (the start point), degrees."""
    lon_deg: float = 18.0
    """Longitude of the origin, degrees."""


@dataclass(frozen=True)
class PolygonConfig:
    n_sides: int
    """Number of waypoints in a lap."""
    leg_m: float
    """Leg length d, m."""
    turn_deg: float
    """Heading change at each waypoint, degrees."""
    alt_m: float
    """Waypoint altitude, m MSL."""
    clockwise: bool = True
    """Turn right at each waypoint."""
    start_heading_deg: float = 0.0
    """Heading of the first leg, degrees from north."""


@dataclass(frozen=True)
class ZigzagConfig:
    n_waypoints: int
    """Number of waypoints (flown once)."""
    leg_m: float
    """d, m: the first leg's length; leg j is d * growth^(j-1)."""
    alpha_step_deg: float
    """alpha_j = (-1)^(j-1) * j * alpha_step, degrees from north."""
    growth: float
    """Leg growth factor (1.1 in the paper)."""
    alt_m: float
    """Waypoint altitude, m MSL."""


@dataclass(frozen=True)
class RandomTurnsConfig:
    n_waypoints: int
    """Number of waypoints (flown once)."""
    leg_m: float
    """d, m: the first leg's length, and the shortest of the others."""
    leg_m_max: float
    """The longest leg after the first, m."""
    turn_deg_min: float
    """The smallest turn at a waypoint, degrees."""
    turn_deg_max: float
    """The largest turn at a waypoint, degrees (left or right with equal odds)."""
    alt_m: float
    """Waypoint altitude, m MSL."""
    seed: int = 0
    """The draw (``flightmath.tracks.random_turns_track``); DAgger gives each flight its
    own (``training.experiments.dagger``)."""
    start_heading_deg: float = 0.0
    """Heading of the first leg, degrees from north."""
    reverse_share: float | None = None
    """Each turn after the first reverses the last one's side with this probability (1: a
    zig-zag of random turns); None: every turn's side at even odds."""


@dataclass(frozen=True)
class TrackFile:
    name: str
    """Track name used in logs and reports."""
    generator: Literal["polygon", "zigzag", "random_turns"]
    """Which generator builds the waypoints."""
    origin: OriginConfig = OriginConfig()
    """Geodetic origin of the local frame."""
    polygon: PolygonConfig | None = None
    """Parameters when generator = polygon."""
    zigzag: ZigzagConfig | None = None
    """Parameters when generator = zigzag."""
    random_turns: RandomTurnsConfig | None = None
    """Parameters when generator = random_turns (a training track, drawn from a seed)."""
    mirror_about_y: bool = False
    """Mirror the generated track about the global y-axis (x -> -x)."""
    description: str = ""
    """Free text."""


def load_track(path: str | Path) -> tuple[Track, GeoOrigin]:
    """Build the track described by a track file, with its geodetic origin."""
    spec = from_dict(TrackFile, read_yaml(path), source=str(path))
    return build_track(spec, source=str(path))


def build_track(spec: TrackFile, source: str = "<track>") -> tuple[Track, GeoOrigin]:
    params = getattr(spec, spec.generator)
    if params is None:
        raise ConfigError(
            f"{source}: generator is {spec.generator!r} but key {spec.generator!r} is missing"
        )
    try:
        if spec.generator == "polygon":
            track = polygon_track(
                spec.name,
                n_sides=params.n_sides,
                leg_m=params.leg_m,
                turn_deg=params.turn_deg,
                alt_m=params.alt_m,
                start_heading_deg=params.start_heading_deg,
                clockwise=params.clockwise,
            )
        elif spec.generator == "random_turns":
            track = random_turns_track(
                spec.name,
                seed=params.seed,
                n_waypoints=params.n_waypoints,
                leg_m=params.leg_m,
                leg_m_max=params.leg_m_max,
                turn_deg_min=params.turn_deg_min,
                turn_deg_max=params.turn_deg_max,
                alt_m=params.alt_m,
                start_heading_deg=params.start_heading_deg,
                reverse_share=params.reverse_share,
            )
        else:
            track = zigzag_track(
                spec.name,
                n_waypoints=params.n_waypoints,
                leg_m=params.leg_m,
                alpha_step_deg=params.alpha_step_deg,
                growth=params.growth,
                alt_m=params.alt_m,
            )
    except TrackError as exc:
        raise ConfigError(f"{source}: {exc}") from exc
    if spec.mirror_about_y:
        track = track.mirrored(spec.name)
    return track, GeoOrigin(spec.origin.lat_deg, spec.origin.lon_deg)
