"""Heartbeat identity, stream rates, SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM, frame order."""

import pytest
from bridge_fixture import running_bridge
from mavclient import Client
from pymavlink.dialects.v20 import ardupilotmega as M

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def realtime():
    with running_bridge("--clock", "realtime") as (proc, port):
        yield port


def test_heartbeat_identity(realtime):
    c = Client(realtime)
    hb = c.wait("HEARTBEAT")
    assert (hb.get_srcSystem(), hb.get_srcComponent()) == (1, M.MAV_COMP_ID_AUTOPILOT1)
    assert hb.type == M.MAV_TYPE_FIXED_WING
    assert hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.custom_mode == 0  # ArduPlane MANUAL
    assert hb.system_status == M.MAV_STATE_ACTIVE
    assert hb.get_msgbuf()[0] == 0xFD  # MAVLink 2
    c.close()


def _rates(msgs, types):
    """Messages per simulated second, from time stamps / counts."""
    att = [m.time_boot_ms for m in msgs if m.get_type() == "ATTITUDE"]
    span_s = (att[-1] - att[0]) / 1000.0
    return {t: sum(m.get_type() == t for m in msgs) / span_s for t in types}, span_s


def test_default_stream_rates_in_realtime(realtime):
    c = Client(realtime)
    c.collect(0.3)
    msgs = c.collect(3.0)
    types = ["ATTITUDE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED", "RC_CHANNELS", "VFR_HUD", "SYS_STATUS", "SYSTEM_TIME", "HEARTBEAT"]  # fmt: skip
    rates, span_s = _rates(msgs, types)
    assert 2.5 < span_s < 3.5  # realtime: 3 s of wall is about 3 s of simulation
    for t in ("ATTITUDE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED", "RC_CHANNELS"):
        assert rates[t] == pytest.approx(10.0, rel=0.15), t
    assert rates["VFR_HUD"] == pytest.approx(4.0, rel=0.3)
    for t in ("SYS_STATUS", "SYSTEM_TIME", "HEARTBEAT"):
        assert 0.6 <= rates[t] <= 1.7, t
    c.close()


def test_frames_share_a_stamp_and_end_with_attitude(realtime):
    c = Client(realtime)
    c.collect(0.2)
    msgs = [m for m in c.collect(1.5) if hasattr(m, "time_boot_ms")]
    # within a frame every stamped message has the same time; ATTITUDE closes it
    start = next(i for i, m in enumerate(msgs) if m.get_type() == "ATTITUDE") + 1
    frame = []
    n_frames = 0
    for m in msgs[start:]:
        frame.append(m)
        if m.get_type() == "ATTITUDE":
            assert len({x.time_boot_ms for x in frame}) == 1, [
                (x.get_type(), x.time_boot_ms) for x in frame
            ]
            assert {x.get_type() for x in frame} >= {"GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"}
            frame, n_frames = [], n_frames + 1
    assert n_frames >= 10
    c.close()


def test_set_message_interval_and_request_data_stream():
    with running_bridge("--clock", "speedup:5") as (proc, port):
        c = Client(port)
        ack = c.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 500_000)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        ack = c.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_VFR_HUD, -1)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        c.collect(0.3)
        msgs = c.collect(2.0)
        lpn = [m.time_boot_ms for m in msgs if m.get_type() == "LOCAL_POSITION_NED"]
        n_att = sum(m.get_type() == "ATTITUDE" for m in msgs)
        span_s = (lpn[-1] - lpn[0]) / 1000.0
        assert n_att / span_s == pytest.approx(2.0, rel=0.25)
        assert not any(m.get_type() == "VFR_HUD" for m in msgs)
        # 0 restores the default
        c.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 0)
        ack = c.command(M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        assert c.wait("MESSAGE_INTERVAL").interval_us == 100_000
        # a message the vehicle cannot stream is refused, still with an ACK
        ack = c.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HIL_STATE, 100_000)
        assert ack.result == M.MAV_RESULT_DENIED
        # REQUEST_DATA_STREAM overrides a whole group: POSITION off
        c.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_POSITION, 0, 0)
        c.collect(0.3)
        msgs = c.collect(1.0)
        assert not any(m.get_type() in ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED") for m in msgs)
        assert any(m.get_type() == "ATTITUDE" for m in msgs)
        c.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_POSITION, 5, 1)
        c.collect(0.3)
        assert c.wait("GLOBAL_POSITION_INT")
        # unknown commands get UNSUPPORTED
        assert c.command(M.MAV_CMD_NAV_LOITER_UNLIM).result == M.MAV_RESULT_UNSUPPORTED
        c.close()


def test_time_boot_ms_is_simulation_time():
    with running_bridge("--clock", "speedup:8") as (proc, port):
        c = Client(port)
        a = c.wait("ATTITUDE")
        msgs = c.collect(1.0, types="ATTITUDE")
        sim_s = (msgs[-1].time_boot_ms - a.time_boot_ms) / 1000.0
        assert 5.0 < sim_s < 10.0  # about 8 simulated seconds per wall second
        c.close()


def test_two_clients_and_out_address():
    import socket

    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    sink.settimeout(3.0)
    out_port = sink.getsockname()[1]
    with running_bridge("--clock", "realtime", "--out", f"127.0.0.1:{out_port}") as (proc, port):
        a, b = Client(port, compid=190), Client(port, compid=191)
        for c in (a, b):
            c.collect(0.2)
            types = {m.get_type() for m in c.collect(1.5)}
            assert {"ATTITUDE", "GLOBAL_POSITION_INT", "RC_CHANNELS", "VFR_HUD"} <= types
        data, _ = sink.recvfrom(4096)  # pushed without the sink ever sending
        mav = M.MAVLink(None)
        msgs = mav.parse_buffer(data)
        assert msgs and msgs[0].get_srcSystem() == 1
        a.close()
        b.close()
    sink.close()


def test_sequence_numbers_count_every_message(realtime):
    """Each message the bridge sends carries the next MAVLink sequence number (mod 256),
    as pymavlink's send numbers them: a ground station counts no link loss."""
    c = Client(realtime)
    c.collect(0.3)
    msgs = c.collect(6.5)
    seqs = [m.get_seq() for m in msgs if m.get_srcSystem() == 1]
    assert len(seqs) > 256  # the counter wraps at least once
    gaps = [(b - a) % 256 for a, b in zip(seqs[:-1], seqs[1:], strict=True)]
    assert set(gaps) == {1}, sorted(set(gaps))
    c.close()


def test_unsupported_commands_are_answered_and_counted_without_statustext(tmp_path):
    """A ground station's probes on connect get COMMAND_ACK UNSUPPORTED and count in
    SYS_STATUS errors_count4, but no STATUSTEXT; other rejects are still announced."""
    cfg = tmp_path / "fast_reports.yaml"
    cfg.write_text("status_interval_s: 0.3\n")
    with running_bridge("--clock", "realtime", "--config", str(cfg)) as (proc, port):
        c = Client(port)
        for cmd in (M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_DO_FENCE_ENABLE, M.MAV_CMD_NAV_LAND):
            assert c.command(cmd).result == M.MAV_RESULT_UNSUPPORTED
        msgs = c.collect(1.5)
        texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
        assert not any("rejected" in t for t in texts), texts
        assert c.wait("SYS_STATUS", lambda m: m.errors_count4 >= 3)
        c.override(ch1=2400)  # out of range: clamped, counted and announced
        msgs = c.collect(1.5)
        texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
        assert any("pwm_out_of_range" in t for t in texts), texts
        assert not any("command_unsupported" in t for t in texts), texts
        c.close()


def test_sys_status_reports_what_the_vehicle_has_as_healthy(realtime):
    """Present sensors are enabled and healthy; the fence, which the bridge does not have,
    is healthy but not present, as ArduPilot reports it (no 'fence breach' in a GCS)."""
    c = Client(realtime)
    s = c.wait("SYS_STATUS")
    present, enabled, health = (s.onboard_control_sensors_present,
                                s.onboard_control_sensors_enabled, s.onboard_control_sensors_health)  # fmt: skip
    assert present == enabled and present & health == present
    assert present & M.MAV_SYS_STATUS_SENSOR_GPS and present & M.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
    assert health & M.MAV_SYS_STATUS_GEOFENCE and not present & M.MAV_SYS_STATUS_GEOFENCE
    c.close()
