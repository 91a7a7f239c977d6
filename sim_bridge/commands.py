"""COMMAND_LONG / COMMAND_INT handling: every command gets a COMMAND_ACK.

Supported: SET_MESSAGE_INTERVAL (511), GET_MESSAGE_INTERVAL (510),
REQUEST_MESSAGE (512), REQUEST_AUTOPILOT_CAPABILITIES (520) and the episode
reset MAV_CMD_USER_1 (31010, docs/ARCHITECTURE.md):

    param1  seed (< 0: keep the current one)
    param2  heading, degrees (0 or NaN: the default; use 360 for north)
    param3  altitude, m MSL (0 or NaN: the default)
    param4  airspeed, KCAS (0 or NaN: the default)

Anything else is answered MAV_RESULT_UNSUPPORTED and counted.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from common.errors import BcpilotError
from common.plane_modes import PLANE_MODES

from . import telemetry as tm
from .streams import NAME_OF_ID

log = logging.getLogger("sim_bridge.commands")
M = mavlink2
CMD_RESET = M.MAV_CMD_USER_1  # 31010


def _given(v: float) -> bool:
    return math.isfinite(v) and v != 0.0


class CommandHandler:
    def __init__(self, bridge) -> None:
        self.b = bridge
        self._after: list = []
        self._then: list = []

    def on_command(self, m, peer) -> None:
        if m.target_system not in (1, 0):
            self.b.rejects.add("command_wrong_target")
            return
        if m.get_type() == "COMMAND_INT":
            p = (m.param1, m.param2, m.param3, m.param4, float(m.x), float(m.y), m.z)
        else:
            p = (m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7)
        cmd = m.command
        fn = {
            M.MAV_CMD_SET_MESSAGE_INTERVAL: self._set_interval,
            M.MAV_CMD_GET_MESSAGE_INTERVAL: self._get_interval,
            M.MAV_CMD_REQUEST_MESSAGE: self._request_message,
            M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._capabilities,
            M.MAV_CMD_DO_SET_MODE: self._set_mode,
            CMD_RESET: self._reset,
        }.get(cmd)
        if fn is None:
            self.b.rejects.add("command_unsupported")
            log.info("unsupported command %d from system %d", cmd, m.get_srcSystem())
            result = M.MAV_RESULT_UNSUPPORTED
        else:
            self._after, self._then = [], []
            try:
                result = fn(p, peer)
            except (ValueError, OverflowError, TypeError) as exc:  # e.g. int(NaN)
                log.warning("command %d from system %d refused: %s", cmd, m.get_srcSystem(), exc)
                self.b.rejects.add("command_bad_value")
                result = M.MAV_RESULT_DENIED
                self._after, self._then = [], []
        self.b.link.send_to(
            M.MAVLink_command_ack_message(
                cmd, result, 0, 0, m.get_srcSystem(), m.get_srcComponent()
            ),
            peer,
        )
        for reply in self._after:  # the ACK first, then what was asked for
            self.b.link.send_to(reply, peer)
        for action in self._then:  # e.g. the reset episode's first frame, after its ACK
            action()
        self._after, self._then = [], []

    def _set_mode(self, p, peer) -> int:
        """MAV_CMD_DO_SET_MODE: param1 with MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2 an
        ArduPlane mode number; the new mode is in a HEARTBEAT right after the ACK."""
        if not int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED or int(p[1]) not in PLANE_MODES:
            self.b.rejects.add("command_bad_value")
            return M.MAV_RESULT_DENIED
        b = self.b
        if int(p[1]) != b.mode:
            log.info("mode %s -> %s", PLANE_MODES[b.mode], PLANE_MODES[int(p[1])])
        b.mode = int(p[1])
        self._after.append(tm.heartbeat(b.system_status, b.mode))
        return M.MAV_RESULT_ACCEPTED

    def _set_interval(self, p, peer) -> int:
        if not self.b.streams.set_interval_us(int(p[0]), p[1]):
            self.b.rejects.add("message_unavailable")
            return M.MAV_RESULT_DENIED
        return M.MAV_RESULT_ACCEPTED

    def _get_interval(self, p, peer) -> int:
        us = self.b.streams.interval_us(int(p[0]))
        if us is None:
            return M.MAV_RESULT_DENIED
        self._after.append(M.MAVLink_message_interval_message(int(p[0]), us))
        return M.MAV_RESULT_ACCEPTED

    def _request_message(self, p, peer) -> int:
        msg_id = int(p[0])
        b = self.b
        if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
            self._after.append(tm.heartbeat(b.system_status, b.mode))
        elif msg_id == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            self._capabilities(p, peer)
        elif msg_id == M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN:
            # LOCAL_POSITION_NED's origin (ArduPilot: the EKF origin); here home = the
            # track origin at 0 m MSL.
            o = b.origin
            self._after.append(
                M.MAVLink_gps_global_origin_message(
                    int(round(o.lat_deg * 1e7)), int(round(o.lon_deg * 1e7)), 0, b.epoch_unix_us
                )
            )
        elif msg_id in NAME_OF_ID:
            ms = int(round(b.t_s * 1000.0))
            self._after.append(b._build(NAME_OF_ID[msg_id], b.state, ms))
        else:
            b.rejects.add("message_unavailable")
            return M.MAV_RESULT_DENIED
        return M.MAV_RESULT_ACCEPTED

    def _capabilities(self, p, peer) -> int:
        caps = (
            M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
            | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        )
        self._after.append(
            M.MAVLink_autopilot_version_message(
                caps, 0, 0, 0, 0, bytes(8), bytes(8), bytes(8), 0, 0, 1, bytes(18)
            )
        )
        return M.MAV_RESULT_ACCEPTED

    def _reset(self, p, peer) -> int:
        b = self.b
        seed = None if p[0] < 0 or not math.isfinite(p[0]) else int(p[0])
        ic = b.default_ic
        try:
            if _given(p[1]):
                ic = replace(ic, heading_deg=float(p[1]) % 360.0)
            if _given(p[2]):
                ic = replace(ic, alt_m=float(p[2]))
            if _given(p[3]):
                ic = replace(ic, airspeed_kcas=float(p[3]))
        except ValueError as exc:
            log.warning("reset refused: %s", exc)
            b.rejects.add("command_bad_value")
            return M.MAV_RESULT_DENIED
        self._then.append(b.publish)  # frame 0 of the new episode goes out after the ACK
        try:
            b.reset(seed, ic, publish=False)
        except BcpilotError as exc:  # e.g. the new condition does not trim
            log.error("reset failed: %s; back to the default condition", exc)
            b.reset(seed, b.default_ic, publish=False)
            return M.MAV_RESULT_FAILED
        return M.MAV_RESULT_ACCEPTED
