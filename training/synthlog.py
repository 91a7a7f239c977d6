"""Synthesise a telemetry log of a toy flight, for tests and benchmarks.

NOT a flight simulator and never a source of training data for a real policy:
a point-mass aircraft (coordinated turns, psi_dot = g tan(phi) / V) flown by a
crude proportional pilot around a track. What is real is the log: every record
is a MAVLink 2 frame encoded by pymavlink exactly as the bridge streams them
(docs/ARCHITECTURE.md "Frames on the wire": per 0.1 s frame the due streams,
all stamped with the same time_boot_ms, ATTITUDE last; RC_CHANNELS at frame k
reports the sticks applied during the step that led to frame k), preceded by
a recorder-style mission download, written with ``common.tlog.TlogWriter``.

``sticks[e][k]`` is the stick applied after frame k of episode e, i.e. the
label a correct dataset builder must give frame k.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from common.mav import mission_to_items
from common.tlog import TlogWriter
from flightmath.frames import rotation_global_to_body, wrap_pi
from flightmath.geo import GeoOrigin, ned_from_enu
from flightmath.mission import track_to_mission
from flightmath.sequencer import WaypointSequencer
from flightmath.sticks import stick_to_pwm
from flightmath.tracks import Track

G_M_S2 = 9.80665
DT_S = 0.1


@dataclass(frozen=True)
class SynthFlight:
    """What was flown: per episode, the frame times and the sticks."""

    t_s: list[np.ndarray]
    """(K,) frame times of each episode, s."""
    sticks: list[np.ndarray]
    """(K, 3) stick applied after each frame (the correct label), [-1, 1]."""
    position_enu: list[np.ndarray]
    """(K, 3) true position at each frame, m."""
    n_records: int
    """Records written to the log."""


class _Encoder:
    def __init__(self, sysid: int, compid: int) -> None:
        self.mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)

    def __call__(self, msg) -> bytes:
        buf = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        return buf


def write_synthetic_log(
    path: str | Path,
    track: Track,
    origin: GeoOrigin,
    *,
    episode_s: tuple[float, ...] = (60.0,),
    speed_m_s: float = 230.0,
    rng: np.random.Generator,
    include_mission: bool = True,
    t0_unix_s: float = 1.7e9,
    overwrite: bool = False,
) -> SynthFlight:
    """Write a tlog of ``len(episode_s)`` episodes (vehicle resets between them)."""
    veh = _Encoder(1, mavlink2.MAV_COMP_ID_AUTOPILOT1)
    gcs = _Encoder(255, mavlink2.MAV_COMP_ID_LOG)
    out_t, out_u, out_p = [], [], []
    wall = t0_unix_s
    with TlogWriter(path, overwrite=overwrite) as log:
        log.write(gcs(mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)), wall)
        if include_mission:
            items = mission_to_items(track_to_mission(track, origin), 255, mavlink2.MAV_COMP_ID_LOG)
            log.write(gcs(mavlink2.MAVLink_mission_request_list_message(1, 1, 0)), wall)
            log.write(veh(mavlink2.MAVLink_mission_count_message(255, 155, len(items), 0)), wall)
            for it in items:
                log.write(gcs(mavlink2.MAVLink_mission_request_int_message(1, 1, it.seq, 0)), wall)
                log.write(veh(it), wall)
            log.write(gcs(mavlink2.MAVLink_mission_ack_message(1, 1, 0, 0)), wall)
        for dur in episode_s:
            t, u, p, wall = _fly_episode(log, veh, gcs, track, origin, dur, speed_m_s, rng, wall)
            out_t.append(t)
            out_u.append(u)
            out_p.append(p)
        n = log.records
    return SynthFlight(t_s=out_t, sticks=out_u, position_enu=out_p, n_records=n)


def _fly_episode(log, veh, gcs, track, origin, duration_s, v, rng, wall):
    seq = WaypointSequencer(track)
    pos = track.start_enu.astype(float).copy()
    roll, pitch, yaw = 0.0, 0.0, track.start_heading_rad
    u_prev = np.zeros(3)
    ts, us, ps = [], [], []
    n_frames = int(round(duration_s / DT_S))
    roll_rate = pitch_rate = yaw_rate = 0.0
    for k in range(n_frames):
        t_ms = int(round(k * DT_S * 1000))
        vel = v * np.array(
            [math.cos(pitch) * math.sin(yaw), math.cos(pitch) * math.cos(yaw), math.sin(pitch)]
        )
        # Body rates p, q, r from the Euler-angle rates of the last step.
        p = roll_rate - yaw_rate * math.sin(pitch)
        q = pitch_rate * math.cos(roll) + yaw_rate * math.sin(roll) * math.cos(pitch)
        r = -pitch_rate * math.sin(roll) + yaw_rate * math.cos(roll) * math.cos(pitch)
        ned, vned = ned_from_enu(pos), ned_from_enu(vel)
        lat, lon, alt = origin.to_geodetic(pos)
        if k % 10 == 0:
            log.write(veh(mavlink2.MAVLink_heartbeat_message(1, 3, 129, 0, 4, 3)), wall)
            log.write(gcs(mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)), wall)
            log.write(veh(mavlink2.MAVLink_sys_status_message(0, 0, 0, 500, 12000, -1, -1, 0, 0, 0, 0, 0, 0)), wall)  # fmt: skip
        log.write(veh(mavlink2.MAVLink_global_position_int_message(
            t_ms, int(lat * 1e7), int(lon * 1e7), int(alt * 1000), int(alt * 1000),
            int(vned[0] * 100), int(vned[1] * 100), int(vned[2] * 100),
            int(math.degrees(yaw) % 360 * 100))), wall)  # fmt: skip
        log.write(veh(mavlink2.MAVLink_local_position_ned_message(t_ms, *ned, *vned)), wall)
        if k % 3 == 0:
            log.write(veh(mavlink2.MAVLink_vfr_hud_message(v, v, int(math.degrees(yaw)) % 360, 70, alt, vel[2])), wall)  # fmt: skip
        pwm = [stick_to_pwm(u_prev[0]), stick_to_pwm(u_prev[1]), 1700, stick_to_pwm(u_prev[2])]
        log.write(veh(mavlink2.MAVLink_rc_channels_message(
            t_ms, 8, *pwm, 1500, 1500, 1500, 1000, *([65535] * 10), 255)), wall)  # fmt: skip
        log.write(veh(mavlink2.MAVLink_attitude_message(t_ms, roll, pitch, yaw, p, q, r)), wall)

        # The pilot: steer for the current waypoint, hold its altitude.
        seq.update(pos, rotation_global_to_body(roll, pitch, yaw), k * DT_S)
        wp = seq.current()
        err = float(wrap_pi(math.atan2(wp[0] - pos[0], wp[1] - pos[1]) - yaw))
        roll_cmd = float(np.clip(1.5 * err, -1.2, 1.2))
        pitch_cmd = float(np.clip(0.003 * (wp[2] - pos[2]), -0.15, 0.15))
        u = np.array(
            [
                2.0 * (roll_cmd - roll) + 0.005 * rng.standard_normal(),
                4.0 * (pitch_cmd - pitch) + 0.5 * (1 / max(math.cos(roll), 0.3) - 1),
                0.2 * (roll_cmd - roll) + 0.005 * rng.standard_normal(),
            ]
        ).clip(-1.0, 1.0)
        ts.append(k * DT_S)
        us.append(u)
        ps.append(pos.copy())

        # Point-mass step.
        roll_rate = 2.0 * u[0]
        pitch_rate = 0.25 * u[1] - 0.05 * pitch
        yaw_rate = G_M_S2 * math.tan(roll) / v
        roll = float(np.clip(roll + roll_rate * DT_S, -1.4, 1.4))
        pitch = pitch + pitch_rate * DT_S
        yaw = float(wrap_pi(yaw + yaw_rate * DT_S))
        pos = pos + vel * DT_S
        u_prev = u
        wall += DT_S / 20.0  # the log's wall clock: 20x faster than real time
    return np.array(ts), np.array(us), np.array(ps), wall
