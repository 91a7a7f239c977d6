"""MAVLink 2 frames packed and parsed as pymavlink does, without its byte-by-byte parser.

pymavlink stays the codec (MAVLINK.md, issue 18): every message here is its message
class, built by its constructor from its own struct layout, and every frame this module
does not handle is handed to pymavlink itself. What is left out is bookkeeping that a
frame of our flights never needs: the parser's buffer round trips (``parse_char`` is
called once per message and re-slices its buffer each time), ``MAVLink_header`` objects
built twice, and the CRC object.

- ``parse_buffer(mav, data)`` returns what ``mav.parse_buffer(data)`` returns and leaves
  ``mav`` as pymavlink would (buffer, expected length, counters). It decodes unsigned
  MAVLink 2 frames of plain messages itself (no arrays); at the first frame it cannot (a
  signed or MAVLink 1 frame, a bad CRC, an unknown id, garbage, a frame cut short, a
  parser with a signing key, a callback or bytes left over from an earlier read) it hands
  the rest of the datagram to ``mav.parse_buffer``, so errors, BAD_DATA reasons and
  statistics are pymavlink's own.
- ``pack(msg, mav)`` returns ``msg.pack(mav)``'s bytes and sets the same attributes on
  ``msg`` (``_payload``, ``_header``, ``_msgbuf``, ``_crc``); ``frame(msg, mav)`` returns
  the same bytes and leaves ``msg`` alone (a sender that discards its messages); a signing
  link or a message with arrays is packed by pymavlink. ``send(mav, msg)`` is
  ``mav.send(msg)``.

``tests/common/test_mavcodec.py`` holds both equal to pymavlink on recorded flights (every
message of a real bridge's tlogs, field for field and byte for byte, and the parser's state
after each datagram), on every plain message class of both dialects, and on broken input.
"""

from __future__ import annotations

import struct
import sys
from dataclasses import dataclass
from operator import attrgetter, itemgetter

_MARKER_V2 = 253
_HEADER_LEN_V2 = 10
_CRC = struct.Struct("<H")
_NONE = object()  # not looked up yet


@dataclass(frozen=True)
class _Layout:
    cls: type
    unpacker: struct.Struct
    size: int
    crc_extra: bytes  # one byte, appended to the CRC's input
    order: object  # the wire tuple -> the constructor's arguments
    wire: object | None  # a message -> its fields in wire order (None: pymavlink packs it)
    strings: tuple[int, ...]  # constructor arguments that are strings (zeros stripped)
    msg_id: int  # the class's (a message may have a field named ``id``)
    id_bytes: bytes  # the 3-byte message id of the header


def _layout(cls) -> _Layout | None:
    if not getattr(cls, "fieldnames", None):
        return None  # not a message class (BAD_DATA, an unknown id): pymavlink's
    if cls.lengths and sum(cls.lengths) != len(cls.lengths):
        return None  # arrays: pymavlink's own regrouping
    fmt = cls.unpacker.format
    fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
    orders = list(cls.orders)
    if len(orders) == 1:
        only = orders[0]

        def order(t, only=only):
            return (t[only],)
    else:
        order = itemgetter(*orders)
    # pymavlink strips the zeros off every field that unpacks as bytes ('s' and 'c')
    codes = [_field_code(fmt, w) for w in range(len(cls.ordered_fieldnames))]
    strings = tuple(i for i, w in enumerate(orders) if codes[w][-1] in "sc")
    wire = None
    if "c" not in "".join(codes):  # pymavlink packs a string from its raw bytes, ``_NAME_raw``
        names = [f"_{n}_raw" if c[-1] == "s" else n
                 for n, c in zip(cls.ordered_fieldnames, codes, strict=True)]  # fmt: skip
        wire = attrgetter(*names) if len(names) > 1 else (lambda m, n=names[0]: (getattr(m, n),))
    mid = cls.id
    return _Layout(cls, cls.unpacker, cls.unpacker.size, bytes([cls.crc_extra]), order, wire,
                   strings, mid, bytes([mid & 0xFF, (mid >> 8) & 0xFF, mid >> 16]))  # fmt: skip


def _field_code(fmt: str, index: int) -> str:
    """The struct code of the ``index``-th field of a pymavlink format ('<Iff10s...')."""
    codes, count = [], ""
    for ch in fmt.lstrip("<>=!@"):
        if ch.isdigit():
            count += ch
            continue
        codes.append(count + ch)
        count = ""
    return codes[index]


class _Dialect:
    """One pymavlink dialect module's layouts, built on first use."""

    def __init__(self, module) -> None:
        self.module = module
        self.header = module.MAVLink_header
        self.crc = getattr(module, "mcrf4xx", None)  # fastcrc's, as pymavlink uses it (or None)
        self.layouts: dict[int, _Layout | None] = {}
        self.packing: dict[type, _Layout | None] = {}
        self.map = module.mavlink_map
        self.v2 = float(module.WIRE_PROTOCOL_VERSION) == 2.0  # a v1.0 module packs MAVLink 1

    def layout(self, msg_id: int) -> _Layout | None:
        try:
            return self.layouts[msg_id]
        except KeyError:
            cls = self.map.get(msg_id)
            lay = None if cls is None else _layout(cls)
            self.layouts[msg_id] = lay
            return lay

    def layout_of(self, cls) -> _Layout | None:
        """The layout of a message class, for packing it."""
        try:
            return self.packing[cls]
        except KeyError:
            lay = self.packing[cls] = _layout(cls)
            return lay


_DIALECTS: dict[str, _Dialect | None] = {}  # module name -> its dialect (None: not one)


def _dialect(obj) -> _Dialect | None:
    """The dialect module of a pymavlink object (a ``MAVLink`` parser or a message), or
    None when its class is not one of a dialect module's own (a subclass elsewhere, which
    may override what this module would bypass: pymavlink's then)."""
    return _dialect_of_module(type(obj).__module__)


def parse_buffer(mav, data) -> list | None:
    """``mav.parse_buffer(data)``: the messages of one datagram (None when there are none)."""
    d = _dialect(mav)
    if (d is None or type(mav) is not d.module.MAVLink or not d.v2 or d.crc is None
            or not isinstance(data, (bytes, bytearray)) or not data
            or len(mav.buf) != mav.buf_index or mav.signing.secret_key is not None
            or mav.callback is not None or d.module.MAVLINK_IGNORE_CRC):  # fmt: skip
        return mav.parse_buffer(data)  # (an empty datagram too: it clears the prefix error)
    crcf = d.crc
    n = len(data)
    out: list = []
    i = 0
    header, layouts = d.header, d.layouts
    while i < n:
        if n - i < _HEADER_LEN_V2 + 2 or data[i] != _MARKER_V2 or data[i + 2] != 0:
            break  # MAVLink 1, signed, garbage or a cut frame: pymavlink's
        mlen = data[i + 1]
        end = i + _HEADER_LEN_V2 + mlen + 2
        if end > n:
            break
        msg_id = data[i + 7] | (data[i + 8] << 8) | (data[i + 9] << 16)
        lay = layouts.get(msg_id, _NONE)
        if lay is _NONE:
            lay = d.layout(msg_id)
        if lay is None:
            break
        frame = bytearray(data[i:end])
        crc = frame[-2] | (frame[-1] << 8)
        if crcf(lay.crc_extra, crcf(memoryview(frame)[1:-2], 0xFFFF)) != crc:
            break  # pymavlink names the bad CRC
        payload = bytes(frame[_HEADER_LEN_V2:-2])
        if mlen < lay.size:
            payload += bytes(lay.size - mlen)
        elif mlen > lay.size:
            payload = payload[: lay.size]
        args = lay.order(lay.unpacker.unpack(payload))
        if lay.strings:
            args = list(args)
            for k in lay.strings:
                args[k] = args[k].rstrip(b"\x00")
        m = lay.cls(*args)
        m._signed = False
        m._msgbuf = frame
        m._payload = frame[6:-2]  # pymavlink's own slice (from the v1 header's length)
        m._crc = crc
        m._header = header(msg_id, 0, frame[3], mlen, frame[4], frame[5], frame[6])
        out.append(m)
        i = end
    if i:  # what pymavlink's parse_char would have counted for these frames
        mav.total_bytes_received += i
        mav.total_packets_received += len(out)
        mav.expected_length = _HEADER_LEN_V2 + 2
        mav.have_prefix_error = False
    if i < n:
        rest = mav.parse_buffer(data[i:] if i else data)
        if rest:
            out.extend(rest)
    return out or None


_HEAD_ID = struct.Struct("<BBBBBBB3s")  # the MAVLink 2 header, the message id as 3 bytes
_PACKERS: dict[type, tuple | None] = {}


def _packer(cls) -> tuple | None:
    """What packing ``cls`` needs, or None where pymavlink packs it (arrays, a char field,
    a MAVLink 1 module, no fast CRC)."""
    try:
        return _PACKERS[cls]
    except KeyError:
        pass
    d = _dialect_of_module(cls.__module__)
    lay = None if d is None or d.map.get(cls.id) is not cls else d.layout_of(cls)
    p = None  # (a class outside its dialect's map, a subclass, is pymavlink's)
    if lay is not None and d.v2 and d.crc is not None and lay.wire is not None:
        p = (lay.unpacker.pack, lay.wire, lay.id_bytes, lay.crc_extra, d.crc, d.header,
             lay.msg_id)  # fmt: skip
    _PACKERS[cls] = p
    return p


def _dialect_of_module(name: str) -> _Dialect | None:
    try:
        return _DIALECTS[name]
    except KeyError:
        pass
    module = sys.modules.get(name)
    ok = all(hasattr(module, a) for a in ("mavlink_map", "MAVLink_header", "MAVLink", "x25crc"))
    d = _DIALECTS[name] = _Dialect(module) if ok else None
    return d


def frame(msg, mav) -> bytes:
    """The bytes of ``msg.pack(mav)`` (``mav``'s sequence number and ids; the caller
    advances the sequence, as ``MAVLink.send`` does), leaving ``msg`` as it was: for a
    sender that discards its messages once packed (the bridge). pymavlink packs what this
    does not (and then sets its attributes as it always does)."""
    p = _PACKERS.get(type(msg), _NONE)
    if p is _NONE:
        p = _packer(type(msg))
    if p is None or mav.signing.sign_outgoing:
        return msg.pack(mav)
    payload = p[0](*p[1](msg))
    stripped = payload.rstrip(b"\x00")  # MAVLink 2 drops trailing zeros, keeps one byte
    payload = stripped if stripped else payload[:1]
    try:
        head = _HEAD_ID.pack(_MARKER_V2, len(payload), 0, 0, mav.seq, mav.srcSystem,
                             mav.srcComponent, p[2])  # fmt: skip
    except struct.error:  # a sequence number or id out of range: pymavlink's error
        return msg.pack(mav)
    body = head + payload
    crc = p[4]
    return body + _CRC.pack(crc(p[3], crc(body[1:], 0xFFFF)))


def pack(msg, mav) -> bytes:
    """``msg.pack(mav)``: the same bytes, and the same attributes set on ``msg``
    (``_payload``, ``_header``, ``_msgbuf``, ``_crc``), as pymavlink's ``_pack`` sets them."""
    p = _PACKERS.get(type(msg), _NONE)
    if p is _NONE:
        p = _packer(type(msg))
    if p is None or mav.signing.sign_outgoing:
        return msg.pack(mav)
    buf = frame(msg, mav)  # (an id out of range raises from pymavlink's pack, as it would)
    plen = buf[1]
    msg._payload = buf[10 : 10 + plen]
    msg._header = p[5](p[6], 0, 0, plen, mav.seq, mav.srcSystem, mav.srcComponent)
    msg._msgbuf = bytearray(buf)
    msg._crc = buf[-2] | (buf[-1] << 8)
    return buf


def send(mav, msg) -> None:
    """``mav.send(msg)``: packed as above, written to ``mav.file``, numbered and counted,
    and handed to the send callback (the recorder), as pymavlink's ``MAVLink.send`` does."""
    buf = pack(msg, mav)
    mav.file.write(buf)
    mav.seq = (mav.seq + 1) % 256
    mav.total_packets_sent += 1
    mav.total_bytes_sent += len(buf)
    cb = mav.send_callback
    if (
        cb is not None
        and mav.send_callback_args is not None
        and mav.send_callback_kwargs is not None
    ):
        cb(msg, *mav.send_callback_args, **mav.send_callback_kwargs)
