"""Seeded sensor and environment imperfections (issue 2, "Realism options").

The FDM state stays exact; ``Realism.observe`` turns it into what the
telemetry reports: white noise on attitude and rates, a GPS that fixes at
``gps_rate_hz`` and reports each fix ``gps_latency_s`` late (with its own
noise), and a whole-telemetry latency of whole frames. Wind and turbulence
are JSBSim's own atmosphere properties, seeded through ``simulation/randomseed``.
Same seed => same noise, so lockstep runs stay repeatable.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

import numpy as np

from flightmath.geo import GeoOrigin

from .config import RealismConfig
from .vehicle import FT_M, Vehicle, VehicleState

_HISTORY_S = 10.0


class Realism:
    def __init__(self, cfg: RealismConfig, period_s: float, origin: GeoOrigin) -> None:
        self.cfg = cfg
        self.period_s = period_s
        self.origin = origin
        self.lag_frames = int(round(cfg.telemetry_latency_s / period_s))
        n = int(math.ceil((_HISTORY_S + cfg.telemetry_latency_s + cfg.gps_latency_s) / period_s))
        self._history: deque[VehicleState] = deque(maxlen=max(2, n))
        self.rng = np.random.default_rng(0)
        self._fix_t: float | None = None
        self._fix: VehicleState | None = None
        self.wind_speed_m_s = cfg.wind_speed_m_s
        self.wind_from_deg = cfg.wind_from_deg

    def reset(self, seed: int, vehicle: Vehicle) -> None:
        """A new episode: reseed, clear the history, set wind and turbulence on the FDM."""
        self.rng = np.random.default_rng(seed)
        self._history.clear()
        self._fix_t, self._fix = None, None
        c = self.cfg
        vehicle.set_property("simulation/randomseed", float(seed % 2_000_000_000))
        self.apply_wind(vehicle)
        if c.turbulence_severity > 0:
            vehicle.set_property("atmosphere/turb-type", 3.0)  # Milspec (Dryden)
            vehicle.set_property(
                "atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps",
                c.turbulence_wind_20ft_m_s / FT_M,
            )
            vehicle.set_property("atmosphere/turbulence/milspec/severity", c.turbulence_severity)
        else:
            vehicle.set_property("atmosphere/turbulence/milspec/severity", 0.0)

    def apply_wind(self, vehicle: Vehicle) -> None:
        """Steady wind on the FDM (SIM_WIND_SPD / SIM_WIND_DIR may change it live)."""
        frm = math.radians(self.wind_from_deg)
        # the wind blows *from* wind_from_deg: its velocity points the other way
        spd = self.wind_speed_m_s
        vehicle.set_wind(-spd * math.cos(frm), -spd * math.sin(frm))

    def observe(self, s: VehicleState) -> VehicleState:
        """The reported state for the frame whose true state is ``s``."""
        c = self.cfg
        self._history.append(s)
        if not c.enabled:
            return s
        h = self._history
        rep = h[max(0, len(h) - 1 - self.lag_frames)]
        fix = self._gps_fix(rep.t_s)
        rng = self.rng
        out = replace(
            rep,
            lat_deg=fix.lat_deg,
            lon_deg=fix.lon_deg,
            alt_m=fix.alt_m,
            alt_agl_m=fix.alt_agl_m,
            enu_m=fix.enu_m,
            vel_enu_m_s=fix.vel_enu_m_s,
        )
        if c.attitude_noise_rad > 0:
            d = rng.normal(0.0, c.attitude_noise_rad, 3)
            yaw = (rep.yaw_rad + d[2] + math.pi) % (2 * math.pi) - math.pi
            pitch = min(math.pi / 2, max(-math.pi / 2, rep.pitch_rad + d[1]))
            roll = (rep.roll_rad + d[0] + math.pi) % (2 * math.pi) - math.pi
            out = replace(out, roll_rad=roll, pitch_rad=pitch, yaw_rad=yaw)
        if c.rate_noise_rad_s > 0:
            d = rng.normal(0.0, c.rate_noise_rad_s, 3)
            out = replace(
                out,
                p_rad_s=rep.p_rad_s + d[0],
                q_rad_s=rep.q_rad_s + d[1],
                r_rad_s=rep.r_rad_s + d[2],
            )
        return out

    def _gps_fix(self, t_s: float) -> VehicleState:
        """The latest GPS fix available at ``t_s`` (sample-and-hold, delayed, noisy)."""
        c = self.cfg
        t_avail = t_s - c.gps_latency_s
        if c.gps_rate_hz > 0:
            t_avail = math.floor(t_avail * c.gps_rate_hz + 1e-6) / c.gps_rate_hz
        if self._fix is not None and self._fix_t is not None and abs(t_avail - self._fix_t) < 1e-9:
            return self._fix
        # the newest recorded true state at or before t_avail (the oldest if none yet)
        chosen = self._history[0]
        for st in reversed(self._history):
            if st.t_s <= t_avail + 1e-9:
                chosen = st
                break
        if c.position_noise_m > 0:
            enu = chosen.enu_m + self.rng.normal(0.0, c.position_noise_m, 3)
            lat, lon, alt = self.origin.to_geodetic(enu)
            chosen = replace(chosen, enu_m=enu, lat_deg=lat, lon_deg=lon, alt_m=alt)
        self._fix_t, self._fix = t_avail, chosen
        return chosen
