"""CRC-valid hostile messages (NaN/inf fields) reach the handlers; the bridge must answer
them like an autopilot (DENIED / ignored), count them, and keep streaming."""

from __future__ import annotations

import math
import time

import pytest
from bridge_fixture import running_bridge
from mavclient import Client
from pymavlink.dialects.v20 import ardupilotmega as M

pytestmark = pytest.mark.slow
NAN = float("nan")


def test_nan_commands_missions_and_params_are_refused_not_fatal():
    with running_bridge("--clock", "realtime") as (proc, port):
        c = Client(port)
        for cmd in (
            M.MAV_CMD_SET_MESSAGE_INTERVAL,
            M.MAV_CMD_GET_MESSAGE_INTERVAL,
            M.MAV_CMD_REQUEST_MESSAGE,
        ):
            c.mav.command_long_send(1, 1, cmd, 0, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
            ack = c.wait("COMMAND_ACK", timeout=3)
            assert ack.command == cmd and ack.result == M.MAV_RESULT_DENIED
        # a NaN interval for a real message must not silently stop the stream
        c.mav.command_long_send(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 30, NAN, 0, 0, 0, 0, 0)
        assert c.wait("COMMAND_ACK", timeout=3).result == M.MAV_RESULT_DENIED
        # a float-form mission item with NaN / inf coordinates
        c.mav.mission_count_send(1, 1, 2, 0)
        time.sleep(0.3)
        c.mav.mission_item_send(
            1, 1, 0, 0, M.MAV_CMD_DO_JUMP, 0, 1, 1, -1, 0, 0, NAN, math.inf, 0, 0
        )
        # RC_OVERRIDE_TIME = 0 would make every override lapse at once: refused
        c.mav.param_set_send(1, 1, b"RC_OVERRIDE_TIME", 0.0, M.MAV_PARAM_TYPE_REAL32)
        pv = c.wait("PARAM_VALUE", timeout=3)
        assert pv.param_id == "RC_OVERRIDE_TIME" and pv.param_value == pytest.approx(3.0)
        time.sleep(0.3)
        assert proc.poll() is None
        c.wait("ATTITUDE", timeout=3)
        status = c.wait("SYS_STATUS", timeout=3)
        counts = (
            status.errors_count1,
            status.errors_count2,
            status.errors_count3,
            status.errors_count4,
        )
        assert sum(counts) > 0 and status.errors_comm > 0


def test_reset_ack_comes_before_the_new_episode():
    with running_bridge("--clock", "lockstep") as (proc, port):
        c = Client(port)
        c.mav.command_long_send(1, 1, M.MAV_CMD_USER_1, 0, 5, 0, 0, 0, 0, 0, 0)
        seen = []
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and "COMMAND_ACK" not in seen:
            m = c.conn.recv_match(type=["COMMAND_ACK", "ATTITUDE"], blocking=True, timeout=1)
            if m is not None:
                seen.append(m.get_type())
        assert "COMMAND_ACK" in seen
        # the first frame after the ACK is frame 0 of the new episode
        att = c.wait("ATTITUDE", timeout=3)
        assert att.time_boot_ms == 0


def test_lockstep_frame_streams_survive_a_gcs_slowing_them():
    """MAVProxy/QGC send REQUEST_DATA_STREAM at low rates; in lockstep the frame's own
    telemetry must keep coming every frame or the pilot and the recorder starve."""
    with running_bridge("--clock", "lockstep") as (proc, port):
        c = Client(port)
        c.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_ALL, 1, 1)
        c.mav.command_long_send(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 30, 1e6, 0, 0, 0, 0, 0)
        c.wait("COMMAND_ACK", timeout=3)
        frames = set()
        seen = {"ATTITUDE": 0, "RC_CHANNELS": 0, "LOCAL_POSITION_NED": 0}
        last_ms = -1
        deadline = time.monotonic() + 10
        while len(frames) < 20 and time.monotonic() < deadline:
            m = c.conn.recv_match(type=list(seen), blocking=True, timeout=1)
            if m is None or m.get_srcSystem() != 1:
                continue
            if m.get_type() == "ATTITUDE" and m.time_boot_ms != last_ms:
                last_ms = m.time_boot_ms
                frames.add(m.time_boot_ms)
                c.mav.rc_channels_override_send(1, 1, 1500, 1500, 65535, 1500, *[65535] * 4)
            seen[m.get_type()] += 1
        assert len(frames) == 20
        assert min(seen.values()) >= 20
