"""Flat, stationary earth around an origin (SPEC.md section 2), as ArduPilot computes it.

Local frame: x east, y north, z up in metres; z is altitude above mean sea
level (the origin is at 0 m MSL).

The projection is ArduPilot's own (``Location::get_distance_NE`` and
``Location::offset`` in libraries/AP_Common/Location.cpp): a sphere's flat-earth
scaling of ``LOCATION_SCALING_FACTOR`` = 0.011131884502145034 m per 1e-7 degree
of latitude (1e-7 deg x pi/180 x 6378137 m), with longitude scaled by the cosine
of the mean of the two latitudes. A real vehicle reports LOCAL_POSITION_NED in
exactly this convention, from its EKF origin, so the companion's track, its
position and the logs all use it too; the bridge computes its LOCAL_POSITION_NED
with it. It differs from a WGS-84 tangent plane by about 0.3 % in latitude
(15-18 m at 5 km at mid latitudes) -- the discrepancy a WGS-84 track showed
against ArduPlane SITL.

The two directions are exact inverses (the east scale uses the mean latitude,
which ``to_geodetic`` knows once the latitude is solved), so a waypoint sent as
degE7 comes back to within a centimetre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

LOCATION_SCALING_FACTOR_M = 0.011131884502145034
"""ArduPilot's metres per 1e-7 degree of latitude (and of longitude at the equator)."""
_M_PER_DEG = LOCATION_SCALING_FACTOR_M * 1e7


def longitude_scale(lat_deg: float) -> float:
    """ArduPilot's ``longitude_scale``: cos(latitude), floored at 0.01 near the poles."""
    return max(math.cos(math.radians(lat_deg)), 0.01)


@dataclass(frozen=True)
class GeoOrigin:
    """The local frame's origin."""

    lat_deg: float
    """Origin latitude, degrees."""
    lon_deg: float
    """Origin longitude, degrees."""

    def to_local(self, lat_deg: float, lon_deg: float, alt_m: float) -> np.ndarray:
        """(lat, lon, alt MSL) -> local (east, north, up) metres."""
        north = (lat_deg - self.lat_deg) * _M_PER_DEG
        dlon = (lon_deg - self.lon_deg + 180.0) % 360.0 - 180.0
        east = dlon * _M_PER_DEG * longitude_scale(0.5 * (lat_deg + self.lat_deg))
        return np.array([east, north, alt_m])

    def to_geodetic(self, enu_m: np.ndarray) -> tuple[float, float, float]:
        """Local (east, north, up) metres -> (lat deg, lon deg, alt m MSL)."""
        lat = self.lat_deg + float(enu_m[1]) / _M_PER_DEG
        scale = longitude_scale(0.5 * (lat + self.lat_deg))
        lon = self.lon_deg + float(enu_m[0]) / (_M_PER_DEG * scale)
        lon = (lon + 180.0) % 360.0 - 180.0
        return lat, lon, float(enu_m[2])


def local_origin_offset(
    track_origin: GeoOrigin, ekf_lat_deg: float, ekf_lon_deg: float, ekf_alt_m: float
) -> np.ndarray:
    """Where a vehicle's LOCAL_POSITION_NED origin lies in the track's local frame, m.

    ArduPilot reports LOCAL_POSITION_NED relative to its EKF origin (GPS_GLOBAL_ORIGIN),
    not relative to home or the track; adding this offset to ``enu_from_ned(local)``
    gives the position in the track's (east, north, up = altitude MSL) frame.
    """
    return track_origin.to_local(ekf_lat_deg, ekf_lon_deg, ekf_alt_m)


def enu_from_ned(ned: np.ndarray) -> np.ndarray:
    """(north, east, down) -> (east, north, up)."""
    n, e, d = ned
    return np.array([e, n, -d], dtype=float)


def ned_from_enu(enu: np.ndarray) -> np.ndarray:
    """(east, north, up) -> (north, east, down)."""
    e, n, u = enu
    return np.array([n, e, -u], dtype=float)
