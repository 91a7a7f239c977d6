"""Track <-> mission waypoints (pure; the MAVLink encoding lives in common.mav).

A mission as the vehicle stores it (MAVLINK.md "Mission protocol"):
    seq 0      home = the local frame's origin (lat, lon, 0 m MSL)
    seq 1..N   NAV_WAYPOINT at each track waypoint (lat, lon, alt MSL)
    seq N+1    DO_JUMP to seq 1, repeat -1 -- only on a closed track (laps)
The start point is the home position at the first waypoint's altitude, and
the leg length d is the first leg's length (true of every task track).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geo import GeoOrigin
from .tracks import Track, TrackError


@dataclass(frozen=True)
class MissionWaypoints:
    """Geodetic form of a track."""

    home_lat_deg: float
    home_lon_deg: float
    waypoints_lla: tuple[tuple[float, float, float], ...]
    """(lat deg, lon deg, alt m MSL) of each waypoint, in flying order."""
    closed: bool


def track_to_mission(track: Track, origin: GeoOrigin) -> MissionWaypoints:
    if np.linalg.norm(track.start_enu[:2]) > 1e-6:
        raise TrackError(f"track {track.name!r}: a mission needs the start at the origin")
    return MissionWaypoints(
        home_lat_deg=origin.lat_deg,
        home_lon_deg=origin.lon_deg,
        waypoints_lla=tuple(origin.to_geodetic(w) for w in track.waypoints_enu),
        closed=track.closed,
    )


def track_from_mission(mission: MissionWaypoints, name: str = "mission") -> tuple[Track, GeoOrigin]:
    if not mission.waypoints_lla:
        raise TrackError("mission has no waypoints after home")
    origin = GeoOrigin(mission.home_lat_deg, mission.home_lon_deg)
    wps = np.array([origin.to_local(*lla) for lla in mission.waypoints_lla])
    start = np.array([0.0, 0.0, wps[0, 2]])
    leg_m = float(np.linalg.norm(wps[0, :2] - start[:2]))
    if leg_m <= 0:
        raise TrackError("mission's first waypoint is at home: no leg length")
    track = Track(name=name, waypoints_enu=wps, closed=mission.closed, leg_m=leg_m, start_enu=start)
    return track, origin
