"""common.mavcodec: pymavlink's ``parse_buffer`` and ``pack``, held equal on our own flights.

The reference is pymavlink itself, run beside the fast path on the same bytes: every
message of a real in-process flight's tlog (the bridge's telemetry, the companion's
overrides, heartbeats, mission and parameter traffic, DEBUG_VECT labels), cut into
datagrams every way, broken on purpose, and packed again; plus every plain message class
of both dialects with random field values."""

from __future__ import annotations

import random
import struct

import pytest
from pymavlink.dialects.v20 import all as mav_all
from pymavlink.dialects.v20 import ardupilotmega as mav_apm

from common import mavcodec
from training.experiments.inprocess import fly_inprocess
from training.experiments.rollout import EpisodeSpec

DIALECTS = (mav_apm, mav_all)


def _frames(tlog) -> list[bytes]:
    """The MAVLink frames of a tlog, in order (8-byte time stamp, then the frame)."""
    data, out, i = tlog.read_bytes(), [], 0
    while i < len(data):
        f = data[i + 8 :]
        if f[0] == 253:
            n = 12 + f[1] + (13 if f[2] & 1 else 0)
        else:
            n = 8 + f[1]
        out.append(bytes(f[:n]))
        i += 8 + n
    return out


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    """A short real flight (the expert with an expert shadow, the realism bridge: sensor
    noise and every stream), recorded by the companion."""
    tmp = tmp_path_factory.mktemp("codec")
    spec = EpisodeSpec(name="codec", out_dir=str(tmp), pilot="expert", shadow="expert",
                       track="configs/tracks/task1.yaml", seed=3, waypoints=1,
                       max_sim_s=120.0, bridge_config="configs/bridge/realism.yaml")  # fmt: skip
    rec = fly_inprocess(spec)
    assert rec["exit_code"] == 0, rec["exit_reason"]
    out = _frames(tmp / "codec.tlog")
    types = {mav_all.MAVLink(None).decode(bytearray(f)).get_type() for f in out}
    assert {"ATTITUDE", "GLOBAL_POSITION_INT", "RC_CHANNELS_OVERRIDE", "DEBUG_VECT",
            "HEARTBEAT", "SYS_STATUS", "VFR_HUD"} <= types  # fmt: skip
    assert len(out) > 1000
    return out


def _parser(module, *, robust=True):
    p = module.MAVLink(None, srcSystem=1, srcComponent=1)
    p.robust_parsing = robust
    return p


def _fields(m) -> dict:
    """Every attribute of a message, the header's by value, with its type."""
    out = {}
    for k, v in vars(m).items():
        if hasattr(v, "msgId"):  # MAVLink_header
            v = vars(v)
        out[k] = (type(v), v)
    return out


def _state(p) -> tuple:
    return (bytes(p.buf[p.buf_index :]), p.expected_length, p.have_prefix_error,
            p.total_bytes_received, p.total_packets_received, p.total_receive_errors)  # fmt: skip


def _both(module, datagrams, *, robust=True) -> tuple[int, int]:
    """Feed the same datagrams to pymavlink and to the fast path; everything must agree,
    exceptions included. Returns the number of messages and of the bytes that the fast
    path handed to pymavlink."""
    ref, fast, n = _parser(module, robust=robust), _parser(module, robust=robust), 0
    handed = [0]
    own = fast.parse_buffer

    def counted(d):
        handed[0] += len(d)
        return own(d)

    fast.parse_buffer = counted
    for d in datagrams:
        try:
            want, err = ref.parse_buffer(d), None
        except module.MAVError as exc:
            want, err = None, str(exc)
        if err is None:
            got = mavcodec.parse_buffer(fast, d)
        else:
            with pytest.raises(module.MAVError) as info:
                mavcodec.parse_buffer(fast, d)
            assert str(info.value) == err
            got = None
        assert (want is None) == (got is None)
        for a, b in zip(want or [], got or [], strict=True):
            assert type(a) is type(b)
            assert _fields(a) == _fields(b)
        assert _state(ref) == _state(fast)
        n += len(want or [])
    return n, handed[0]


def _datagrams(frames, per: int) -> list[bytes]:
    return [b"".join(frames[i : i + per]) for i in range(0, len(frames), per)]


@pytest.mark.parametrize("module", DIALECTS, ids=["ardupilotmega", "all"])
@pytest.mark.parametrize("per", [1, 6, 40])
def test_a_flight_parses_as_pymavlink_parses_it(frames, module, per):
    n, handed = _both(module, _datagrams(frames, per))
    assert n == len(frames)
    # the fast path decoded it (not pymavlink behind it): what it handed on is at most the
    # companion's first heartbeats where they went out as MAVLink 1 (before the process
    # chose MAVLink 2: it depends on what was imported first) and the rest of their datagrams
    v1 = [i for i, f in enumerate(frames) if f[0] != 253]
    assert not v1 or v1[-1] < 50
    assert handed <= sum(len(f) for f in frames[: v1[-1] + per if v1 else 0])


@pytest.mark.parametrize("module", DIALECTS, ids=["ardupilotmega", "all"])
def test_datagrams_cut_anywhere(frames, module):
    """A stream cut at random bytes: frames left half in the parser's buffer."""
    rng = random.Random(7)
    stream = b"".join(frames[:800])
    cuts = sorted(rng.sample(range(1, len(stream)), 300))
    pieces = [stream[a:b] for a, b in zip([0, *cuts], [*cuts, len(stream)], strict=True)]
    assert _both(module, pieces)[0] == 800


@pytest.mark.parametrize("robust", [True, False])
def test_broken_frames_are_pymavlink_s_errors(frames, robust):
    """A bad CRC, garbage, a cut frame, an unknown id, a MAVLink 1 frame, a bad
    incompatibility flag, each in the middle of good frames."""
    module = mav_all
    good = frames[100:106]
    bad_crc = bytearray(good[2])
    bad_crc[12] ^= 0x55
    unknown = bytearray(good[1])
    unknown[7:10] = b"\xfe\xfe\x00"
    flags = bytearray(good[3])
    flags[2] = 0x04
    v1 = module.MAVLink_heartbeat_message(1, 2, 3, 4, 5, 3).pack(
        _parser(module), force_mavlink1=True
    )
    cases = [
        good[0] + bytes(bad_crc) + good[3],
        b"\x00\x11garbage" + good[0],
        good[0] + good[1][:9],
        good[2][9:] + good[4],
        good[0] + bytes(unknown) + good[5],
        bytes(v1) + good[0],
        good[0] + bytes(flags) + good[1],
        good[0] + good[1] + b"\xfd",
        b"",
    ]
    for case in cases:  # one parser pair through all of them: state carries over
        _both(module, [case, good[4], good[5]], robust=robust)


def test_signed_frames_and_signing_parsers_go_to_pymavlink(frames):
    key = bytes(range(32))
    sender = _parser(mav_apm)
    sender.signing.secret_key, sender.signing.sign_outgoing = key, True
    sender.signing.timestamp = 1
    signed = []
    for i in range(20):
        m = mav_apm.MAVLink_attitude_message(i, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
        signed.append(m.pack(sender))
        sender.seq = (sender.seq + 1) % 256
    assert _both(mav_apm, [frames[0] + signed[0] + frames[1], *signed[1:]])[0] == 22
    ref, fast = _parser(mav_apm), _parser(mav_apm)
    for p in (ref, fast):
        p.signing.secret_key = key
    for d in [b"".join(signed[:5]), frames[0], *signed[5:]]:
        want, got = ref.parse_buffer(d), mavcodec.parse_buffer(fast, d)
        assert [_fields(m) for m in want or []] == [_fields(m) for m in got or []]
    assert ref.signing.goodsig_count == fast.signing.goodsig_count == 20


@pytest.mark.parametrize("module", DIALECTS, ids=["ardupilotmega", "all"])
def test_packing_a_flight_again(frames, module):
    """Every message of the flight decoded, then packed again by both with the frame's
    own sequence number and ids: the same bytes and the same attributes set."""
    n = fast_packed = 0
    for f in frames:
        a = module.MAVLink(None).decode(bytearray(f))
        b = module.MAVLink(None).decode(bytearray(f))
        h = a.get_header()
        ref = module.MAVLink(None, srcSystem=h.srcSystem, srcComponent=h.srcComponent)
        fast = module.MAVLink(None, srcSystem=h.srcSystem, srcComponent=h.srcComponent)
        ref.seq = fast.seq = h.seq
        want = a.pack(ref)
        got = mavcodec.pack(b, fast)
        assert type(want) is type(got) and want == got
        assert _fields(a) == _fields(b)
        c = module.MAVLink(None).decode(bytearray(f))
        before = _fields(c)
        assert mavcodec.frame(c, fast) == want  # the bytes alone, the message untouched
        fast_packed += mavcodec._packer(type(c)) is not None
        if mavcodec._packer(type(c)) is not None:  # (pymavlink's pack sets them)
            assert _fields(c) == before
        n += bytes(want) == f
    assert fast_packed == len(frames)  # every one, strings too
    # and they are the bytes that were on the wire (but any MAVLink 1 heartbeats, above)
    assert n == sum(f[0] == 253 for f in frames) > 1000


def _value(code: str, rng: random.Random):
    if code == "f":
        return struct.unpack("<f", struct.pack("<f", rng.uniform(-1e6, 1e6)))[0]
    if code == "d":
        return rng.uniform(-1e12, 1e12)
    size = struct.calcsize("<" + code)
    lo, hi = (
        (0, 2 ** (8 * size) - 1)
        if code.isupper()
        else (-(2 ** (8 * size - 1)), 2 ** (8 * size - 1) - 1)
    )
    return rng.choice([0, lo, hi, rng.randint(lo, hi)])


@pytest.mark.parametrize("module", DIALECTS, ids=["ardupilotmega", "all"])
def test_every_plain_message_class(module):
    """Every class the fast path packs and parses, with random values, zeros (trailing
    zeros dropped, one byte kept) and extremes, against pymavlink."""
    rng = random.Random(11)
    classes = [c for c in module.mavlink_map.values() if mavcodec._layout(c) is not None]
    packed = 0
    for cls in classes:
        lay = mavcodec._layout(cls)
        fmt = cls.unpacker.format
        for trial in range(4):
            values = {}
            for name in cls.fieldnames:
                w = cls.ordered_fieldnames.index(name)
                code = mavcodec._field_code(fmt, w)
                if code[-1] in "sc":
                    values[name] = b"" if trial == 0 else b"ab"
                else:
                    values[name] = 0 if trial == 0 else _value(code, rng)
            a = cls(**values)
            b = cls(**values)
            ref, fast = module.MAVLink(None, 7, 9), module.MAVLink(None, 7, 9)
            ref.seq = fast.seq = trial * 60
            want = a.pack(ref)
            got = mavcodec.pack(b, fast)
            assert want == got, cls.__name__
            assert mavcodec.frame(cls(**values), fast) == want, cls.__name__
            assert _fields(a) == _fields(b), cls.__name__
            packed += lay.wire is not None
            n, handed = _both(module, [bytes(want), bytes(want) + bytes(want)])
            assert n == 3 and handed == 0, cls.__name__  # decoded here, not by pymavlink
    assert len(classes) > 100 and packed > 100


def test_a_signing_sender_is_pymavlink_s(frames):
    key = bytes(range(32))
    senders = []
    for _ in range(2):
        s = _parser(mav_apm)
        s.signing.secret_key, s.signing.sign_outgoing, s.signing.timestamp = key, True, 5
        senders.append(s)
    m1 = mav_apm.MAVLink_attitude_message(1, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
    m2 = mav_apm.MAVLink_attitude_message(1, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
    assert m1.pack(senders[0]) == mavcodec.pack(m2, senders[1])
    assert _fields(m1) == _fields(m2)


class _File:
    def __init__(self):
        self.data = []

    def write(self, b):
        self.data.append(bytes(b))


def test_send_is_pymavlink_s_send():
    """The file write, the sequence number, the counters and the recorder's callback."""
    seen = {"ref": [], "fast": []}
    conns = {}
    for k in seen:
        c = mav_all.MAVLink(_File(), srcSystem=255, srcComponent=190)
        c.seq = 250
        c.set_send_callback(lambda m, k=k: seen[k].append(m.get_msgbuf()))
        conns[k] = c
    for i in range(10):
        args = (1, 1, 1500 + i, 1500, 65535, 1500 - i, 65535, 65535, 65535, 65535)
        conns["ref"].rc_channels_override_send(*args)
        mavcodec.send(conns["fast"], conns["fast"].rc_channels_override_encode(*args))
    ref, fast = conns["ref"], conns["fast"]
    assert ref.file.data == fast.file.data and len(ref.file.data) == 10
    assert (ref.seq, ref.total_packets_sent, ref.total_bytes_sent) == (
        fast.seq, fast.total_packets_sent, fast.total_bytes_sent)  # fmt: skip
    assert seen["ref"] == seen["fast"] and fast.seq == 4


def test_what_a_review_found():
    """An empty datagram clears the prefix error as pymavlink's does; a sender id out of
    range, a message pymavlink cannot pack, a subclass elsewhere, input that is not bytes:
    each as pymavlink has it (its errors, its attributes)."""
    hb = mav_apm.MAVLink_heartbeat_message(1, 2, 3, 4, 5, 3).pack(_parser(mav_apm))
    _both(mav_apm, [b"\x00", b"", b"\x00" + bytes(hb)], robust=False)
    _both(mav_apm, [b"\x00", b"", b"\x00" + bytes(hb)], robust=True)

    a = mav_apm.MAVLink_heartbeat_message(1, 2, 3, 4, 5, 3)
    b = mav_apm.MAVLink_heartbeat_message(1, 2, 3, 4, 5, 3)
    with pytest.raises(struct.error) as want:
        a.pack(mav_apm.MAVLink(None, 300, 1))
    for fn in (mavcodec.pack, mavcodec.frame):
        with pytest.raises(struct.error) as got:
            fn(b, mav_apm.MAVLink(None, 300, 1))
        assert str(got.value) == str(want.value)
    assert _fields(a) == _fields(b)  # pymavlink set its attributes before it raised

    bad = mav_apm.MAVLink_bad_data(b"\x01\x02", "reason")
    with pytest.raises(NotImplementedError):
        mavcodec.pack(bad, _parser(mav_apm))

    class Sub(mav_apm.MAVLink):
        pass

    class SubMsg(mav_apm.MAVLink_attitude_message):
        pass

    ref, sub = _parser(mav_apm), Sub(None, 1, 1)
    frames = [bytes(hb), bytes(hb) + bytes(hb)]
    for d in frames:
        assert [_fields(m) for m in ref.parse_buffer(d)] == [
            _fields(m) for m in mavcodec.parse_buffer(sub, d)
        ]
    m1, m2 = SubMsg(1, 0.1, 0.2, 0.3, 0, 0, 0), SubMsg(1, 0.1, 0.2, 0.3, 0, 0, 0)
    assert m1.pack(_parser(mav_apm)) == mavcodec.pack(m2, _parser(mav_apm))

    ref, fast = _parser(mav_apm), _parser(mav_apm)
    with pytest.raises(ValueError):
        ref.parse_buffer([*hb, 256])
    with pytest.raises(ValueError):
        mavcodec.parse_buffer(fast, [*hb, 256])
    assert _state(ref) == _state(fast)
    assert [_fields(m) for m in ref.parse_buffer(list(hb))] == [
        _fields(m) for m in mavcodec.parse_buffer(fast, list(hb))
    ]
