"""How differently two aircraft answer the same stick: step responses over MAVLink.

A bridge process per aircraft runs in lockstep; this client (a GCS, sysid 255)
answers every frame with RC_CHANNELS_OVERRIDE: neutral for ``lead_s``, then a
stick step held for ``hold_s``, one axis at a time with an episode reset
(MAV_CMD_USER_1) in between. From the telemetry it measures the peak roll rate
after an aileron step and the peak load factor after an elevator step. The
load factor n = -(body-z . (a - g)) / g comes from the vehicle's reported
velocity (LOCAL_POSITION_NED) differentiated over control frames.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from common import mav as mavio
from common.errors import LinkError
from flightmath.frames import rotation_global_to_body
from flightmath.geo import enu_from_ned
from flightmath.sticks import OVERRIDE_IGNORE, stick_to_pwm

from .rollout import stop_process

G_M_S2 = 9.80665
USER_RESET = 31010  # MAV_CMD_USER_1: episode reset (docs/ARCHITECTURE.md)


def _start_bridge(aircraft: str, track: str, workdir: Path) -> tuple[subprocess.Popen, int]:
    workdir.mkdir(parents=True, exist_ok=True)
    port_file = workdir / f"fdm_{aircraft}.port"
    port_file.unlink(missing_ok=True)
    cmd = [sys.executable, "-m", "sim_bridge", "--aircraft", aircraft, "--listen", "127.0.0.1:0",
           "--port-file", str(port_file), "--clock", "lockstep", "--mission", track]  # fmt: skip
    with open(workdir / f"fdm_{aircraft}.bridge.log", "wb") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise LinkError(f"bridge for {aircraft} exited early (code {proc.returncode})")
        if port_file.exists() and port_file.read_text().strip().isdigit():
            return proc, int(port_file.read_text())
        time.sleep(0.02)
    stop_process(proc)
    raise LinkError(f"bridge for {aircraft} did not start within 60 s")


def _fly_step(conn, u_step: np.ndarray, *, lead_s: float, hold_s: float) -> dict:
    """Answer frames with the stick schedule; return per-frame time, attitude, rates, velocity."""
    n_lead, n_hold = round(lead_s * 10), round(hold_s * 10)
    rows = []
    vel = None
    while len(rows) < n_lead + n_hold:
        msg = conn.recv_match(type=["ATTITUDE", "LOCAL_POSITION_NED"], blocking=True, timeout=5.0)
        if msg is None:
            raise LinkError("no telemetry from the bridge for 5 s")
        if msg.get_srcSystem() != mavio.VEHICLE_SYSID:
            continue
        if msg.get_type() == "LOCAL_POSITION_NED":
            vel = enu_from_ned(np.array([msg.vx, msg.vy, msg.vz]))
            continue
        if vel is None:
            continue
        if rows and msg.time_boot_ms <= rows[-1][0]:
            continue  # frame-0 hold re-publishes the same frame
        rows.append(
            (msg.time_boot_ms, msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed, *vel)
        )
        u = u_step if len(rows) > n_lead else np.zeros(3)
        conn.mav.rc_channels_override_send(
            mavio.VEHICLE_SYSID, mavio.VEHICLE_COMPID,
            stick_to_pwm(u[0]), stick_to_pwm(u[1]), OVERRIDE_IGNORE, stick_to_pwm(u[2]),
            OVERRIDE_IGNORE, OVERRIDE_IGNORE, OVERRIDE_IGNORE, OVERRIDE_IGNORE,
        )  # fmt: skip
    a = np.array(rows, dtype=float)
    return {
        "t_s": (a[:, 0] - a[0, 0]) / 1000.0,
        "att": a[:, 1:4],
        "p": a[:, 4],
        "q": a[:, 5],
        "v": a[:, 6:9],
        "n_lead": n_lead,
    }


def _load_factor(resp: dict) -> np.ndarray:
    t, v, att = resp["t_s"], resp["v"], resp["att"]
    acc = np.gradient(v, t, axis=0)
    n = np.empty(len(t))
    for i in range(len(t)):
        body_z = rotation_global_to_body(*att[i])[2]  # body z axis in ENU
        n[i] = -float(body_z @ (acc[i] + np.array([0.0, 0.0, G_M_S2]))) / G_M_S2
    return n


def _reset(conn) -> None:
    conn.mav.command_long_send(
        mavio.VEHICLE_SYSID, mavio.VEHICLE_COMPID, USER_RESET, 0, -1, 0, 0, 0, 0, 0, 0
    )
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
        if ack is not None and ack.command == USER_RESET:
            return
    raise LinkError("bridge did not acknowledge the episode reset")


def step_responses(
    aircraft: str,
    *,
    track: str = "configs/tracks/task1.yaml",
    workdir: Path,
    aileron: float = 0.5,
    elevator: float = 0.3,
    lead_s: float = 1.0,
    hold_s: float = 2.0,
) -> dict:
    """Peak roll rate (aileron step) and peak load factor (elevator step) of one aircraft."""
    proc, port = _start_bridge(aircraft, track, workdir)
    conn = None
    try:
        conn = mavio.connect(f"udpout:127.0.0.1:{port}", source_component=191)
        conn.mav.heartbeat_send(6, 8, 0, 0, 0)  # GCS heartbeat so the bridge streams to us
        mavio.wait_heartbeat(conn, timeout_s=10)
        roll = _fly_step(conn, np.array([aileron, 0, 0]), lead_s=lead_s, hold_s=hold_s)
        _reset(conn)
        pitch = _fly_step(conn, np.array([0, elevator, 0]), lead_s=lead_s, hold_s=hold_s)
    finally:
        if conn is not None:
            conn.close()
        stop_process(proc)
    k0 = roll["n_lead"]
    n = _load_factor(pitch)
    return {
        "aircraft": aircraft,
        "aileron_step": aileron,
        "elevator_step": elevator,
        "hold_s": hold_s,
        "peak_roll_rate_deg_s": float(np.degrees(np.max(np.abs(roll["p"][k0:])))),
        "roll_after_hold_deg": float(np.degrees(roll["att"][-1, 0])),
        "peak_load_factor_g": float(np.max(n[pitch["n_lead"] :])),
        "peak_pitch_rate_deg_s": float(np.degrees(np.max(pitch["q"][pitch["n_lead"] :]))),
        "series": {
            "t_s": roll["t_s"].tolist(),
            "roll_rate_deg_s": np.degrees(roll["p"]).tolist(),
            "pitch_t_s": pitch["t_s"].tolist(),
            "load_factor_g": n.tolist(),
            "step_start_s": float(roll["t_s"][k0]) if k0 < len(roll["t_s"]) else math.nan,
        },
    }
