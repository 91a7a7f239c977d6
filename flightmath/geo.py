"""Flat, stationary earth around an origin (SPEC.md section 2).

Local frame: x east, y north, z up in metres; z is altitude above mean sea
level (the origin is at 0 m MSL). The projection is the tangent-plane
(equirectangular) approximation with WGS-84 radii of curvature at the origin,
accurate to well under a metre over the tracks' ~100 km extent, and exactly
invertible, so a waypoint sent as degE7 comes back to within a centimetre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class GeoOrigin:
    """The local frame's origin."""

    lat_deg: float
    """Origin latitude, degrees."""
    lon_deg: float
    """Origin longitude, degrees."""

    def _radii_m(self) -> tuple[float, float]:
        s = math.sin(math.radians(self.lat_deg))
        w = 1.0 - WGS84_E2 * s * s
        r_north = WGS84_A_M * (1.0 - WGS84_E2) / w**1.5  # meridional
        r_east = WGS84_A_M / math.sqrt(w) * math.cos(math.radians(self.lat_deg))
        return r_north, r_east

    def to_local(self, lat_deg: float, lon_deg: float, alt_m: float) -> np.ndarray:
        """(lat, lon, alt MSL) -> local (east, north, up) metres."""
        r_north, r_east = self._radii_m()
        east = math.radians(lon_deg - self.lon_deg) * r_east
        north = math.radians(lat_deg - self.lat_deg) * r_north
        return np.array([east, north, alt_m])

    def to_geodetic(self, enu_m: np.ndarray) -> tuple[float, float, float]:
        """Local (east, north, up) metres -> (lat deg, lon deg, alt m MSL)."""
        r_north, r_east = self._radii_m()
        lat = self.lat_deg + math.degrees(float(enu_m[1]) / r_north)
        lon = self.lon_deg + math.degrees(float(enu_m[0]) / r_east)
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
