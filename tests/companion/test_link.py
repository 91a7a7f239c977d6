"""The companion's link helpers on a real loopback UDP pair (pymavlink both ends)."""

import time

import pytest
from pymavlink import mavutil

from common.tlog import TlogWriter
from companion.config import LinkConfig
from companion.link import (
    OverrideSender,
    RateMonitor,
    attach_recorder,
    open_link,
    request_rates,
    resolve_connection,
)

M = mavutil.mavlink


@pytest.mark.parametrize(
    "given,want",
    [
        ("udp:127.0.0.1:14550", "udpout:127.0.0.1:14550"),
        ("udp:0.0.0.0:14550", "udpin:0.0.0.0:14550"),
        ("udpin:127.0.0.1:9", "udpin:127.0.0.1:9"),
        ("udpout:10.0.0.2:9", "udpout:10.0.0.2:9"),
        ("tcp:127.0.0.1:5760", "tcp:127.0.0.1:5760"),
        ("/dev/ttyACM0", "/dev/ttyACM0"),
    ],
)
def test_resolve_connection(given, want):
    assert resolve_connection(given) == want


@pytest.fixture()
def pair():
    """(vehicle side listening on a free port, companion side dialling it)."""
    vehicle = mavutil.mavlink_connection(
        "udpin:127.0.0.1:0", source_system=1, source_component=1, dialect="ardupilotmega"
    )
    port = vehicle.port.getsockname()[1]
    comp = open_link(f"udp:127.0.0.1:{port}", LinkConfig())
    yield vehicle, comp
    comp.close()
    vehicle.close()


def _recv(conn, mtype, timeout=2.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = conn.recv_match(type=mtype, blocking=True, timeout=0.1)
        if m is not None:
            return m
    raise AssertionError(f"no {mtype}")


def test_override_channels_and_release(pair):
    vehicle, comp = pair
    s = OverrideSender(comp, throttle_pwm=None)
    s.send((1600, 1400, 1550))
    m = _recv(vehicle, "RC_CHANNELS_OVERRIDE")
    assert (m.get_srcSystem(), m.get_srcComponent()) == (255, 191)
    assert (m.target_system, m.target_component) == (1, 1)
    assert (m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw) == (1600, 1400, 65535, 1550)
    assert (m.chan5_raw, m.chan6_raw, m.chan7_raw, m.chan8_raw) == (65535,) * 4
    s2 = OverrideSender(comp, throttle_pwm=1350)
    s2.send((1500, 1500, 1500))
    assert _recv(vehicle, "RC_CHANNELS_OVERRIDE").chan3_raw == 1350
    s.release()
    m = _recv(vehicle, "RC_CHANNELS_OVERRIDE")
    assert (m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw, m.chan8_raw) == (0, 0, 0, 0, 65535)
    with pytest.raises(AssertionError, match="refusing"):
        s.send((999, 1500, 1500))


def test_rate_requests_fall_back_to_data_streams_without_acks(pair):
    vehicle, comp = pair
    out = request_rates(comp, {"ATTITUDE": 10.0, "LOCAL_POSITION_NED": 10.0}, ack_wait_s=0.3)
    assert out == {"ATTITUDE": "data-stream", "LOCAL_POSITION_NED": "data-stream"}
    got = []
    deadline = time.monotonic() + 2.0
    while (
        time.monotonic() < deadline
        and len([m for m in got if m.get_type() == "REQUEST_DATA_STREAM"]) < 2
    ):
        m = vehicle.recv_match(blocking=True, timeout=0.1)
        if m is not None:
            got.append(m)
    intervals = [m for m in got if m.get_type() == "COMMAND_LONG"]
    assert {int(m.param1) for m in intervals} == {
        M.MAVLINK_MSG_ID_ATTITUDE,
        M.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    }
    assert all(
        m.command == M.MAV_CMD_SET_MESSAGE_INTERVAL and m.param2 == 100000 for m in intervals
    )
    streams = {
        (m.req_stream_id, m.req_message_rate) for m in got if m.get_type() == "REQUEST_DATA_STREAM"
    }
    assert streams == {(M.MAV_DATA_STREAM_EXTRA1, 10), (M.MAV_DATA_STREAM_POSITION, 10)}


def test_recorder_keeps_sent_and_received(pair, tmp_path):
    vehicle, comp = pair
    tlog = TlogWriter(tmp_path / "x.tlog")
    attach_recorder(comp, tlog)
    OverrideSender(comp, throttle_pwm=None).send((1500, 1500, 1500))
    _recv(vehicle, "RC_CHANNELS_OVERRIDE")
    vehicle.mav.attitude_send(1234, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
    _recv(comp, "ATTITUDE")
    tlog.close()
    log = mavutil.mavlink_connection(str(tmp_path / "x.tlog"), dialect="ardupilotmega")
    types = []
    while (m := log.recv_match()) is not None:
        types.append(m.get_type())
    assert types == ["RC_CHANNELS_OVERRIDE", "ATTITUDE"]


def test_rate_monitor_in_vehicle_time():
    r = RateMonitor()
    for ms in (0, 0, 0, 100, 200, 300, 400):  # frame 0 repeated (lockstep hold)
        r.saw("ATTITUDE", ms)
    for ms in (0, 200, 400):
        r.saw("LOCAL_POSITION_NED", ms)
    assert r.rate_hz("ATTITUDE") == pytest.approx(10.0)
    short = r.shortfalls({"ATTITUDE": 10.0, "LOCAL_POSITION_NED": 10.0, "RC_CHANNELS": 10.0}, 0.8)
    assert short == [
        "LOCAL_POSITION_NED arrives at 5.0 Hz (requested 10 Hz)",
        "RC_CHANNELS arrives at 0.0 Hz (requested 10 Hz)",
    ]


def test_rate_requests_use_acks_and_fall_back_only_where_refused(pair):
    import threading

    vehicle, comp = pair
    stop = threading.Event()
    streams = []

    def answer():
        while not stop.is_set():
            m = vehicle.recv_match(blocking=True, timeout=0.05)
            if m is None:
                continue
            if m.get_type() == "COMMAND_LONG":
                ok = int(m.param1) == M.MAVLINK_MSG_ID_ATTITUDE
                res = M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_UNSUPPORTED
                vehicle.mav.command_ack_send(m.command, res)
            elif m.get_type() == "REQUEST_DATA_STREAM":
                streams.append(m.req_stream_id)

    th = threading.Thread(target=answer, daemon=True)
    th.start()
    try:
        out = request_rates(comp, {"ATTITUDE": 10.0, "LOCAL_POSITION_NED": 5.0}, ack_wait_s=2.0)
        time.sleep(0.3)
    finally:
        stop.set()
        th.join()
    assert out == {"ATTITUDE": "interval", "LOCAL_POSITION_NED": "data-stream"}
    assert streams == [M.MAV_DATA_STREAM_POSITION]


def test_a_closed_tcp_link_raises_once_and_refuses_writes():
    """pymavlink prints 'EOF on TCP socket' and returns, forever; ours raises (issue 21)."""
    import socket

    from common.errors import LinkClosedError
    from companion.config import LinkConfig
    from companion.link import link_closed, open_link

    server = socket.create_server(("127.0.0.1", 0))
    conn = open_link(f"tcp:127.0.0.1:{server.getsockname()[1]}", LinkConfig())
    peer, _ = server.accept()
    assert link_closed(conn) is None
    peer.close()
    with pytest.raises(LinkClosedError, match="end of stream"):
        for _ in range(100):
            conn.recv_match(blocking=True, timeout=0.05)
    assert link_closed(conn) == "end of stream (EOF)"
    with pytest.raises(LinkClosedError, match="not sent"):
        conn.mav.heartbeat_send(6, 8, 0, 0, 0)
    server.close()


def _vehicle_frames(tmp_path) -> list[bytes]:
    """The raw frames the bridge sent in a real 15 s lockstep flight, from its tlog."""
    from bridge_fixture import running_bridge
    from companion_proc import run_companion

    tlog = tmp_path / "f.tlog"
    with running_bridge("--clock", "lockstep", "--mission", "configs/tracks/task1.yaml") as (
        _b,
        port,
    ):
        r = run_companion("--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert",
                          "--mission-from-vehicle", "--duration", "15", "--record", str(tlog))  # fmt: skip
    assert r.returncode == 0, r.stderr
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    frames = []
    while (m := log.recv_match()) is not None:
        if m.get_srcSystem() == 1:
            frames.append(bytes(m.get_msgbuf()))
    return frames


@pytest.mark.slow
def test_message_reader_yields_what_recv_match_yields(tmp_path):
    """The control loop's fast receive path against pymavlink's own, on the datagrams of a
    real flight: one frame per datagram, several per datagram, and garbage between."""
    import random
    import socket

    from companion.link import MessageReader

    frames = _vehicle_frames(tmp_path)
    assert len(frames) > 500
    rng = random.Random(7)
    datagrams, i = [], 0
    while i < len(frames):
        n = rng.choice((1, 1, 2, 5))
        datagrams.append(b"".join(frames[i : i + n]))
        i += n
        if rng.random() < 0.02:
            datagrams.append(bytes(rng.randrange(253) for _ in range(40)))  # no start byte

    def receive(use_reader: bool) -> list[tuple]:
        conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255,
                                          dialect="ardupilotmega")  # fmt: skip
        hooked = []
        conn.message_hooks.append(lambda _c, m: hooked.append(m.get_type()))
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        addr = conn.port.getsockname()
        out, reader = [], MessageReader(conn)
        for d in datagrams:
            tx.sendto(d, addr)
            while True:
                m = reader.recv(0.002) if use_reader else conn.recv_match(blocking=True,
                                                                          timeout=0.002)  # fmt: skip
                if m is None:
                    break
                fields = m.to_dict() if m.get_type() != "BAD_DATA" else {}
                out.append((m.get_type(), bytes(m.get_msgbuf()), m.get_srcSystem(), str(fields)))
        tx.close()
        conn.close()
        return out, hooked

    fast, fast_hooks = receive(True)
    ref, ref_hooks = receive(False)
    assert fast == ref
    assert fast_hooks == ref_hooks
    assert sum(t != "BAD_DATA" for t, *_ in fast) == len(frames)
    assert any(t == "BAD_DATA" for t, *_ in fast)  # the garbage was seen as such by both


def test_a_vehicle_leaving_a_tcpin_link_raises_once():
    """``tcpin:`` (the companion listens, the vehicle dials in): pymavlink returns empty
    reads at EOF forever without a word; ours raises LinkClosedError (issue 21)."""
    import socket

    from common.errors import LinkClosedError
    from companion.config import LinkConfig
    from companion.link import link_closed, open_link

    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    conn = open_link(f"tcpin:127.0.0.1:{port}", LinkConfig())
    vehicle = socket.create_connection(("127.0.0.1", port))
    for _ in range(20):  # accepted on the first read
        conn.recv_match(blocking=True, timeout=0.02)
        if conn.port is not None:
            break
    assert conn.port is not None and link_closed(conn) is None
    vehicle.close()
    with pytest.raises(LinkClosedError, match="end of stream"):
        for _ in range(100):
            conn.recv_match(blocking=True, timeout=0.05)
    assert link_closed(conn) == "end of stream (EOF)"
    with pytest.raises(LinkClosedError, match="not sent"):
        conn.mav.heartbeat_send(6, 8, 0, 0, 0)
