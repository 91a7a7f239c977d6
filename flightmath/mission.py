"""Track <-> mission waypoints (pure; the MAVLink encoding lives in common.mav).

A mission as a vehicle serves it (MAVLINK.md "Mission protocol"; ArduPlane):
    seq 0      home: where the vehicle armed (lat, lon, absolute altitude)
    seq 1..N   NAV_WAYPOINT at each track waypoint (lat, lon, alt), possibly among
               other items (NAV_TAKEOFF, DO_ commands), which are skipped
    DO_JUMP    back to the first waypoint, repeat -1 -- a closed track (laps)

What a downloaded mission cannot say is the nominal leg length d that scales the
distance input (eq. 11): home is wherever the vehicle armed, so "home -> first
waypoint" is no leg of the track (on ArduPlane SITL it came out 9,530 m for a
600 m track). ``track_from_mission`` takes d from the caller (the companion's
``--leg-m``, recorded in its tlog) or else from the waypoints themselves: the
shortest leg between consecutive waypoints. That is d on tasks 1 and 2 (every
leg is d) and 1.1 d on task 3 (its legs are d x 1.1^(j-1) from the start point,
which is not a waypoint), so the project's own flights pass d explicitly.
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
    home_alt_m: float = 0.0
    """Home's altitude, m MSL (relative-altitude items are above it)."""


def track_to_mission(track: Track, origin: GeoOrigin) -> MissionWaypoints:
    if np.linalg.norm(track.start_enu[:2]) > 1e-6:
        raise TrackError(f"track {track.name!r}: a mission needs the start at the origin")
    return MissionWaypoints(
        home_lat_deg=origin.lat_deg,
        home_lon_deg=origin.lon_deg,
        waypoints_lla=tuple(origin.to_geodetic(w) for w in track.waypoints_enu),
        closed=track.closed,
    )


def shortest_leg_m(waypoints_enu: np.ndarray, closed: bool) -> float:
    """The shortest horizontal leg between consecutive waypoints (and last -> first when
    closed), ignoring repeated points; NaN for a single waypoint."""
    pts = np.asarray(waypoints_enu, float)[:, :2]
    if closed and len(pts) > 1:
        pts = np.vstack([pts, pts[:1]])
    legs = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    legs = legs[legs > 1e-6]
    return float(legs.min()) if len(legs) else float("nan")


def track_from_mission(
    mission: MissionWaypoints,
    name: str = "mission",
    *,
    frame_origin: GeoOrigin | None = None,
    leg_m: float | None = None,
) -> tuple[Track, GeoOrigin]:
    """The track in a local frame, and that frame's origin.

    ``frame_origin``: the local frame's origin; pass the vehicle's EKF origin
    (GPS_GLOBAL_ORIGIN) so that the track and LOCAL_POSITION_NED share one frame
    exactly. Default: home. The start point is home, at the first waypoint's altitude
    (ArduPilot starts a mission's first leg from where the vehicle is).
    ``leg_m``: the nominal leg length d; default the shortest leg (module docstring).
    """
    if not mission.waypoints_lla:
        raise TrackError("mission has no waypoints after home")
    origin = frame_origin or GeoOrigin(mission.home_lat_deg, mission.home_lon_deg)
    wps = np.array([origin.to_local(*lla) for lla in mission.waypoints_lla])
    home = origin.to_local(mission.home_lat_deg, mission.home_lon_deg, 0.0)
    start = np.array([home[0], home[1], wps[0, 2]])
    if leg_m is None:
        leg_m = shortest_leg_m(wps, mission.closed)
        if not leg_m > 0:
            raise TrackError(
                "mission has a single waypoint: no leg length d between waypoints; "
                "give it (companion --leg-m)"
            )
    track = Track(name=name, waypoints_enu=wps, closed=mission.closed, leg_m=leg_m, start_enu=start)
    return track, origin
