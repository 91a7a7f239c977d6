"""A small pymavlink client for the bridge's end-to-end tests (a GCS or companion)."""

from __future__ import annotations

import os
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as M

IGNORE = 65535
os.environ["MAVLINK20"] = "1"  # pymavlink picks its MAVLink 1 classes otherwise


class Client:
    def __init__(
        self,
        port: int,
        *,
        sysid: int = 255,
        compid: int = 190,
        key: bytes | None = None,
        accept_any: bool = False,
    ):
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}",
            source_system=sysid,
            source_component=compid,
            dialect="ardupilotmega",
        )
        if key is not None:
            self.conn.setup_signing(
                key,
                sign_outgoing=True,
                allow_unsigned_callback=(lambda *a: True) if accept_any else None,
            )
        self.mav = self.conn.mav
        self.last_frame_ms = -1
        self.hello()
        self.heartbeat = self.wait("HEARTBEAT", timeout=10)
        self.conn.target_system, self.conn.target_component = 1, 1

    def hello(self) -> None:
        self.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def wait(self, mtype, cond=None, timeout: float = 5.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            m = self.conn.recv_match(type=mtype, blocking=True, timeout=0.2)
            if m is not None and m.get_srcSystem() == 1 and (cond is None or cond(m)):
                return m
        raise AssertionError(f"no {mtype} within {timeout} s")

    def collect(self, seconds: float, types=None) -> list:
        out, deadline = [], time.monotonic() + seconds
        while time.monotonic() < deadline:
            m = self.conn.recv_match(type=types, blocking=True, timeout=0.05)
            if m is not None and m.get_srcSystem() == 1:
                out.append(m)
        return out

    def frame(self, timeout: float = 5.0) -> dict:
        """Messages up to the next ATTITUDE with a new time_boot_ms (one lockstep frame)."""
        got: dict = {}
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            m = self.conn.recv_match(blocking=True, timeout=0.2)
            if m is None or m.get_srcSystem() != 1:
                continue
            got[m.get_type()] = m
            if m.get_type() == "ATTITUDE" and m.time_boot_ms != self.last_frame_ms:
                self.last_frame_ms = m.time_boot_ms
                return got
        raise AssertionError(f"no new frame within {timeout} s")

    def drain(self) -> None:
        """Drop everything queued; the newest ATTITUDE becomes the current frame."""
        while True:
            m = self.conn.recv_match(blocking=False)
            if m is None:
                time.sleep(0.05)
                m = self.conn.recv_match(blocking=False)
                if m is None:
                    return
            if m.get_type() == "ATTITUDE" and m.get_srcSystem() == 1:
                self.last_frame_ms = m.time_boot_ms

    def override(self, ch1=1500, ch2=1500, ch3=IGNORE, ch4=1500, rest=IGNORE, target=1) -> None:
        self.mav.rc_channels_override_send(target, 1, ch1, ch2, ch3, ch4, rest, rest, rest, rest)

    def fly(self, n: int, **sticks) -> list[dict]:
        """Answer n lockstep frames with the same override; returns the frames."""
        frames = []
        for _ in range(n):
            frames.append(self.frame())
            self.override(**sticks)
        return frames

    def command(self, cmd: int, *params: float, timeout: float = 5.0):
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(1, 1, cmd, 0, *p)
        return self.wait("COMMAND_ACK", lambda m: m.command == cmd, timeout=timeout)

    def request(self, mtype: str, timeout: float = 5.0):
        """MAV_CMD_REQUEST_MESSAGE: the message now, whatever its stream rate."""
        msg_id = getattr(M, f"MAVLINK_MSG_ID_{mtype}")
        self.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, 0, 0, 0, 0, 0, 0)
        return self.wait(mtype, timeout=timeout)

    def close(self) -> None:
        self.conn.close()
