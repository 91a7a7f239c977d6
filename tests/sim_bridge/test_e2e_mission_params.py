"""Mission upload/download (round trip, errors, re-request, cancel) and parameters."""

import time

import numpy as np
import pytest
from bridge_fixture import running_bridge
from mavclient import Client
from pymavlink.dialects.v20 import ardupilotmega as M

from common.mav import download_mission, items_to_mission, mission_to_items, upload_mission
from common.trackfile import load_track
from flightmath.mission import track_from_mission, track_to_mission

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def bridge():
    with running_bridge("--clock", "speedup:4", "--mission", "configs/tracks/task1.yaml") as (
        p,
        port,
    ):
        yield port


def test_preloaded_track_downloads_as_the_track(bridge):
    c = Client(bridge)
    items = download_mission(c.conn)
    track, origin = track_from_mission(items_to_mission(items))
    ref, ref_origin = load_track("configs/tracks/task1.yaml")
    np.testing.assert_allclose(track.waypoints_enu, ref.waypoints_enu, atol=0.05)
    assert track.closed and track.leg_m == pytest.approx(15000.0, abs=0.05)
    assert origin == ref_origin
    c.close()


def test_upload_round_trip_and_clear(bridge):
    c = Client(bridge)
    t3, o3 = load_track("configs/tracks/task3.yaml")
    items = mission_to_items(track_to_mission(t3, o3), 1, 1)
    assert upload_mission(c.conn, items) == M.MAV_MISSION_ACCEPTED
    back = download_mission(c.conn)
    assert len(back) == len(items)
    for a, b in zip(items[1:], back[1:], strict=True):
        assert (a.seq, a.command, a.x, a.y, a.z) == (b.seq, b.command, b.x, b.y, b.z)
    # the old float MISSION_REQUEST form is served too
    c.mav.mission_request_send(1, 1, 2)
    it = c.wait("MISSION_ITEM")
    # float32 degrees: one ULP at 59 deg is 3.8e-6
    assert it.seq == 2 and it.x == pytest.approx(items[2].x / 1e7, abs=4e-6)
    c.mav.mission_clear_all_send(1, 1)
    assert c.wait("MISSION_ACK").type == M.MAV_MISSION_ACCEPTED
    c.mav.mission_request_list_send(1, 1)
    assert c.wait("MISSION_COUNT").count == 1  # ArduPlane: home is always item 0
    # put task 1 back for the other tests
    t1, o1 = load_track("configs/tracks/task1.yaml")
    assert upload_mission(c.conn, mission_to_items(track_to_mission(t1, o1), 1, 1)) == 0
    c.close()


def test_wrong_sequence_rerequest_and_cancel(bridge):
    c = Client(bridge)
    t1, o1 = load_track("configs/tracks/task1.yaml")
    items = mission_to_items(track_to_mission(t1, o1), 1, 1)
    c.mav.mission_count_send(1, 1, len(items))
    req = c.wait("MISSION_REQUEST_INT")
    assert req.seq == 0
    c.mav.send(items[2])  # out of sequence
    assert c.wait("MISSION_ACK").type == M.MAV_MISSION_INVALID_SEQUENCE
    c.mav.send(items[0])
    assert c.wait("MISSION_REQUEST_INT", lambda m: m.seq == 1).seq == 1
    # now fall silent: about 1 s later the item is requested again
    t0 = time.monotonic()
    c.wait("MISSION_REQUEST_INT", lambda m: m.seq == 1, timeout=3)
    assert 0.6 < time.monotonic() - t0 < 2.5
    ack = c.wait("MISSION_ACK", timeout=12)
    assert ack.type == M.MAV_MISSION_OPERATION_CANCELLED
    assert 6.5 < time.monotonic() - t0 < 11
    # the stored mission was kept
    assert len(download_mission(c.conn)) == len(items)
    c.mav.mission_request_int_send(1, 1, 99)
    assert c.wait("MISSION_ACK").type == M.MAV_MISSION_INVALID_SEQUENCE
    c.close()


def test_parameters(bridge):
    c = Client(bridge)
    c.mav.param_request_list_send(1, 1)
    first = c.wait("PARAM_VALUE")
    names = {first.param_id}
    while len(names) < first.param_count:
        names.add(c.wait("PARAM_VALUE").param_id)
    assert {"RC_OVERRIDE_TIME", "MAV_GCS_SYSID", "RC1_REVERSED", "SIM_RATE_HZ"} <= names
    c.mav.param_request_read_send(1, 1, b"RC_OVERRIDE_TIME", -1)
    assert c.wait("PARAM_VALUE", lambda m: m.param_id == "RC_OVERRIDE_TIME").param_value == 3.0
    c.mav.param_set_send(1, 1, b"RC_OVERRIDE_TIME", 1.5, M.MAV_PARAM_TYPE_REAL32)
    pv = c.wait("PARAM_VALUE", lambda m: m.param_id == "RC_OVERRIDE_TIME")
    assert pv.param_value == 1.5
    c.mav.param_request_read_send(1, 1, b"", pv.param_index)
    assert c.wait("PARAM_VALUE", lambda m: m.param_index == pv.param_index).param_value == 1.5
    # read-only and out-of-range writes answer the unchanged value
    c.mav.param_set_send(1, 1, b"SIM_RATE_HZ", 50, M.MAV_PARAM_TYPE_REAL32)
    assert c.wait("PARAM_VALUE", lambda m: m.param_id == "SIM_RATE_HZ").param_value == 120.0
    c.mav.param_set_send(1, 1, b"RC1_REVERSED", 7, M.MAV_PARAM_TYPE_INT32)
    assert c.wait("PARAM_VALUE", lambda m: m.param_id == "RC1_REVERSED").param_value == 0
    # an unknown name is ignored and counted
    before = c.request("SYS_STATUS").errors_count4
    c.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1, M.MAV_PARAM_TYPE_REAL32)
    c.mav.param_request_read_send(1, 1, b"NOPE", -1)
    time.sleep(0.3)
    assert c.request("SYS_STATUS").errors_count4 >= before + 2
    c.mav.param_set_send(1, 1, b"RC_OVERRIDE_TIME", 3.0, M.MAV_PARAM_TYPE_REAL32)
    c.close()


def test_mavlink_ftp_is_answered_at_once_so_a_gcs_falls_back(bridge):
    """MAVProxy's parameter fetch opens @PARAM/param.pck by FTP first: the bridge, which has
    no files, answers NAK FileNotFound at once (and ACKs a session reset)."""
    from pymavlink import mavftp_op as op
    from pymavlink.mavftp import FtpError

    c = Client(bridge)
    c.wait("HEARTBEAT")
    for opcode, want, error in ((op.OP_ResetSessions, op.OP_Ack, None),
                                (op.OP_OpenFileRO, op.OP_Nack, FtpError.FileNotFound),
                                (op.OP_ReadFile, op.OP_Nack, FtpError.InvalidSession),
                                (99, op.OP_Nack, FtpError.UnknownCommand)):  # fmt: skip
        path = bytearray(b"@PARAM/param.pck") if opcode == op.OP_OpenFileRO else None
        req = op.FTP_OP(seq=7, session=42, opcode=opcode, size=len(path or b""), req_opcode=0,
                        burst_complete=0, offset=0, payload=path).pack()  # fmt: skip
        c.mav.file_transfer_protocol_send(0, 1, 1, list(req + bytearray(251 - len(req))))
        r = c.wait("FILE_TRANSFER_PROTOCOL", timeout=2.0)
        body = bytes(r.payload)
        assert (body[0] | body[1] << 8, body[2], body[3], body[5]) == (8, 42, want, opcode)
        if error is None:
            assert body[4] == 0
        else:
            assert body[4] == 1 and body[12] == error
    c.close()


def test_item_0_is_the_vehicles_home_whatever_was_uploaded(bridge):
    """ArduPlane serves item 0 as home (where it armed; the bridge: the ground below the
    episode's start), not the uploaded item 0 (issue 9 item 2)."""
    c = Client(bridge)
    t1, o1 = load_track("configs/tracks/task1.yaml")
    items = mission_to_items(track_to_mission(t1, o1), 1, 1)
    items[0].x += int(0.3 * 1e7)  # an uploaded "home" 33 km north
    items[0].z = 1234.0
    assert upload_mission(c.conn, items) == M.MAV_MISSION_ACCEPTED
    c.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                            M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0, 0, 0, 0, 0, 0)  # fmt: skip
    pos = c.wait("GLOBAL_POSITION_INT")
    home = download_mission(c.conn)[0]
    assert home.frame == M.MAV_FRAME_GLOBAL_INT and home.command == M.MAV_CMD_NAV_WAYPOINT
    # the start (1524 m up, jittered about the track origin), on the ground
    assert (
        abs(home.x - o1.lat_deg * 1e7) < 0.05 * 1e7 and abs(home.y - o1.lon_deg * 1e7) < 0.05 * 1e7
    )
    assert home.z == pytest.approx((pos.alt - pos.relative_alt) / 1000.0, abs=1.0)
    track, _ = track_from_mission(items_to_mission(download_mission(c.conn)))
    assert track.leg_m == pytest.approx(15000.0, abs=0.05)  # from the waypoints, not home
    upload_mission(c.conn, mission_to_items(track_to_mission(t1, o1), 1, 1))
    c.close()
