"""Read the vehicle's telemetry out of a tlog (pymavlink does all the decoding).

Only messages from the vehicle (system 1, component 1 by default) are used:
LOCAL_POSITION_NED, ATTITUDE and RC_CHANNELS, in arrival order, and the
shadow pilot's DEBUG_VECT ``SHADOW`` labels from any other source (the companion
with ``--shadow``; ``common.mav.shadow_message``), a person's shadow labels as
MANUAL_CONTROL from ``shadow_manual_sysid`` (a ground station the vehicle does not
obey; each is stamped with the frame during which it arrived), and the
mission (MISSION_COUNT / MISSION_ITEM_INT seq 0..N-1) as it was downloaded by
the recorder or the companion while logging.

The vehicle clock is ``time_boot_ms`` (simulation time on the bridge). When the
ATTITUDE stream's time goes back (by more than ``reset_backjump_s``; default 0)
the vehicle was reset (a new episode): a new *segment* starts there, and each
segment is rebuilt with a fresh ``StatePipeline``. This is exactly the
companion's rule (it starts a new episode on that ATTITUDE), so the position
sample that precedes it goes to the old pipeline, as it did live.

Reading: pymavlink's tlog reader (``mavutil.mavlink_connection``) indexes the
file by message type; the frames of the types above are decoded by pymavlink's
``MAVLink.decode`` (CRC checked) in file order. Corrupt or truncated frames are
skipped and counted: ``bad_frames`` fail to decode (bad CRC, bad length),
``unreadable_frames`` are cut off by the end of the file (a crash while
writing). The counts cover the types the builder reads; the index skips over
bytes that do not start a frame.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pymavlink import mavutil

from common.errors import LogFormatError
from common.mav import LEG_M_NAME, is_shadow
from flightmath.geo import local_origin_offset

TELEMETRY_TYPES = ("LOCAL_POSITION_NED", "ATTITUDE", "RC_CHANNELS")
MISSION_TYPES = ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM")
#: Event kinds in a segment's arrival-ordered stream.
POSITION, ATTITUDE = 0, 1


@dataclass
class Segment:
    """One episode of a log: messages between two vehicle resets, in arrival order."""

    events: list[tuple] = field(default_factory=list)
    """(POSITION, time_boot_ms, x, y, z, vx, vy, vz) NED fields as sent, or
    (ATTITUDE, time_boot_ms, roll, pitch, yaw, p, q, r)."""
    rc_time_boot_ms: list[int] = field(default_factory=list)
    """RC_CHANNELS time stamps, ms."""
    rc_pwm_us: list[tuple[int, int, int]] = field(default_factory=list)
    """RC_CHANNELS channels 1, 2, 4 (aileron, elevator, rudder), us."""
    shadow_time_boot_ms: list[int] = field(default_factory=list)
    """Frame stamps the shadow pilot's labels answer (DEBUG_VECT time_usec / 1000), ms."""
    shadow_u: list[tuple[float, float, float]] = field(default_factory=list)
    """The shadow pilot's would-be sticks (aileron, elevator, rudder), [-1, 1]."""


@dataclass
class VehicleLog:
    """What a tlog holds about the vehicle."""

    path: Path
    sha256: str
    size_bytes: int
    segments: list[Segment]
    mission_items: list | None
    """The vehicle's mission items seq 0..N-1 (last complete download), or None."""
    counts: dict[str, int]
    """messages_indexed, messages_read, bad_frames, unreadable_frames,
    other_source, out_of_order, and one entry per telemetry type."""
    ekf_origin: tuple[float, float, float] | None = None
    """GPS_GLOBAL_ORIGIN (lat deg, lon deg, alt m MSL): the origin of LOCAL_POSITION_NED,
    as the companion or recorder asked the vehicle for it; None if the log has none."""
    leg_m: float | None = None
    """The leg length d the companion flew with (its NAMED_VALUE_FLOAT ``BC_LEG_M``), or
    None (then d comes from the mission's waypoints)."""
    params: dict[str, float] = field(default_factory=dict)
    """The vehicle's parameters as the log saw them (PARAM_VALUE, last value of each):
    the RCn_* that map its RC_CHANNELS back to sticks."""

    def ned_origin_offset(self, track_origin) -> np.ndarray | None:
        """Where this log's LOCAL_POSITION_NED origin lies in the track frame (None: the
        track origin itself, bcpilot's bridge convention)."""
        if self.ekf_origin is None:
            return None
        return local_origin_offset(track_origin, *self.ekf_origin)


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_vehicle_log(
    path: str | Path,
    *,
    vehicle_system: int = 1,
    vehicle_component: int = 1,
    reset_backjump_s: float = 0.0,
    shadow_manual_sysid: int | None = None,
) -> VehicleLog:
    """Collect the vehicle's telemetry and mission from a tlog (see module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise LogFormatError(f"{path}: no such log file")
    size = path.stat().st_size
    if size == 0:
        raise LogFormatError(f"{path}: log is empty")
    try:
        conn = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    except Exception as exc:  # pymavlink raises bare exceptions on unreadable files
        raise LogFormatError(f"{path}: pymavlink cannot open it as a tlog: {exc}") from exc
    wanted = TELEMETRY_TYPES + MISSION_TYPES + (
        "GPS_GLOBAL_ORIGIN", "DEBUG_VECT", "MANUAL_CONTROL", "NAMED_VALUE_FLOAT", "PARAM_VALUE",
    )  # fmt: skip
    counts = dict.fromkeys(
        (
            "messages_read",
            "bad_frames",
            "unreadable_frames",
            "other_source",
            "out_of_order",
            "shadow_labels",
        )
        + TELEMETRY_TYPES,
        0,
    )
    backjump_ms = reset_backjump_s * 1000.0
    segments = [Segment()]
    seg = segments[0]
    last_att_ms = None  # the vehicle clock, as the companion tracks it
    items: dict[int, object] = {}
    mission_count = None
    ekf_origin = None
    leg_m = None
    params: dict[str, float] = {}
    complete_mission = None
    src = (vehicle_system, vehicle_component)
    reader = _indexed_messages if hasattr(conn, "offsets") else _parsed_messages
    try:
        for msg in reader(conn, wanted):
            if msg is BAD or msg is TRUNCATED:
                counts["bad_frames" if msg is BAD else "unreadable_frames"] += 1
                continue
            mtype = msg.get_type()
            counts["messages_read"] += 1
            if (msg.get_srcSystem(), msg.get_srcComponent()) != src:
                if is_shadow(msg):
                    counts["shadow_labels"] += 1
                    seg.shadow_time_boot_ms.append(int(msg.time_usec // 1000))
                    seg.shadow_u.append((msg.x, msg.y, msg.z))
                elif (mtype == "MANUAL_CONTROL" and msg.get_srcSystem() == shadow_manual_sysid
                      and last_att_ms is not None):  # fmt: skip
                    # A person following along on a joystick: MAVLink's MANUAL_CONTROL axes
                    # (x forward = nose down, y right, r yaw right; +-1000) as sticks.
                    counts["shadow_labels"] += 1
                    seg.shadow_time_boot_ms.append(last_att_ms)
                    seg.shadow_u.append((msg.y / 1000.0, -msg.x / 1000.0, msg.r / 1000.0))
                elif mtype == "NAMED_VALUE_FLOAT" and _text(msg.name) == LEG_M_NAME:
                    leg_m = float(msg.value)
                else:
                    counts["other_source"] += 1
                continue
            if mtype in ("DEBUG_VECT", "MANUAL_CONTROL", "NAMED_VALUE_FLOAT"):
                continue  # not telemetry
            if mtype == "PARAM_VALUE":
                params[_text(msg.param_id)] = float(msg.param_value)
                continue
            if mtype in MISSION_TYPES:
                if mtype == "MISSION_COUNT":
                    mission_count, items = msg.count, {}
                elif mission_count is not None and 0 <= msg.seq < mission_count:
                    items[msg.seq] = msg
                    if len(items) == mission_count:
                        complete_mission = [items[i] for i in range(mission_count)]
                continue
            if mtype == "GPS_GLOBAL_ORIGIN":
                ekf_origin = (msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1000.0)
                continue
            t_ms = msg.time_boot_ms
            if mtype == "ATTITUDE":
                if last_att_ms is not None and t_ms < last_att_ms:
                    if last_att_ms - t_ms > backjump_ms:
                        seg = Segment()
                        segments.append(seg)
                    else:
                        counts["out_of_order"] += 1
                        continue
                last_att_ms = t_ms
            counts[mtype] += 1
            if mtype == "ATTITUDE":
                seg.events.append(
                    (ATTITUDE, t_ms, msg.roll, msg.pitch, msg.yaw,
                     msg.rollspeed, msg.pitchspeed, msg.yawspeed)
                )  # fmt: skip
            elif mtype == "LOCAL_POSITION_NED":
                seg.events.append((POSITION, t_ms, msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz))
            else:
                seg.rc_time_boot_ms.append(t_ms)
                seg.rc_pwm_us.append((msg.chan1_raw, msg.chan2_raw, msg.chan4_raw))
        tail = _tail_bytes(conn)
        counts["messages_indexed"] = int(getattr(conn, "_count", counts["messages_read"]))
    finally:
        conn.close()
    counts["truncated_tail_bytes"] = tail
    counts["unreadable_frames"] += 1 if tail > 0 else 0
    segments = [s for s in segments if s.events or s.rc_time_boot_ms or s.shadow_time_boot_ms]
    return VehicleLog(
        path=path,
        sha256=file_sha256(path),
        size_bytes=size,
        segments=segments,
        mission_items=complete_mission,
        counts=counts,
        ekf_origin=ekf_origin,
        leg_m=leg_m,
        params=params,
    )


def _text(field) -> str:
    """A MAVLink char[] field as str (pymavlink gives bytes or str)."""
    if isinstance(field, bytes):
        field = field.decode(errors="replace")
    return str(field).rstrip("\x00")


BAD, TRUNCATED = object(), object()  # markers for frames that did not decode


def _indexed_messages(conn, types: tuple[str, ...]):
    """The frames of ``types`` in file order, decoded by pymavlink (``MAVLink.decode``,
    CRC checked) at the offsets its tlog index found; ``BAD`` for a frame that does
    not decode, ``TRUNCATED`` for one cut off by the end of the file.

    The same frames ``recv_match(type=...)`` returns, without mavfile's
    per-message bookkeeping (about 3x faster)."""
    ids = [conn.name_to_id[t] for t in types if t in conn.name_to_id]
    if not ids:
        return
    offsets = np.sort(np.concatenate([np.asarray(conn.offsets[i], dtype=np.int64) for i in ids]))
    data, size, decode = conn.data_map, conn.data_len, conn.mav.decode
    signed = mavutil.mavlink.MAVLINK_IFLAG_SIGNED
    for ofs in offsets.tolist():
        start = ofs + 8  # after the record's timestamp
        payload_len = data[start + 1]
        if data[start] == 0xFD:  # MAVLink 2: 10-byte header, CRC, optional signature
            end = start + 12 + payload_len + (13 if data[start + 2] & signed else 0)
        else:  # MAVLink 1: 6-byte header, CRC
            end = start + 8 + payload_len
        if end > size:
            yield TRUNCATED
            continue
        try:
            yield decode(bytearray(data[start:end]))
        except mavutil.mavlink.MAVError:  # the dialect module pymavlink decodes with
            yield BAD


def _parsed_messages(conn, types: tuple[str, ...]):
    """Fallback for readers without an index: pymavlink's recv_match."""
    wanted = set(types) | {"BAD_DATA"}
    while (msg := conn.recv_match(type=wanted)) is not None:
        yield BAD if msg.get_type() == "BAD_DATA" else msg


def _tail_bytes(conn) -> int:
    """Bytes after the last frame pymavlink's index found: a record cut short
    before its header was complete (the index never lists it)."""
    offsets = getattr(conn, "offsets", None)
    data = getattr(conn, "data_map", None)
    if not offsets or data is None:
        return 0
    last = max(max(v) for v in offsets.values() if v)
    marker, payload_len = data[last + 8], data[last + 9]
    if marker == 0xFD:
        signed = data[last + 10] & mavutil.mavlink.MAVLINK_IFLAG_SIGNED
        end = last + 8 + 12 + payload_len + (13 if signed else 0)
    else:
        end = last + 8 + 8 + payload_len
    return max(0, conn.data_len - end)


def require_telemetry(log: VehicleLog, *, vehicle_system: int) -> None:
    """LogFormatError naming the first message the dataset needs but the log lacks."""
    for mtype in TELEMETRY_TYPES:
        if log.counts[mtype] == 0:
            raise LogFormatError(
                f"{log.path}: no {mtype} from vehicle system {vehicle_system} "
                f"({log.counts['messages_read']} messages read, "
                f"{log.counts['other_source']} from other sources)"
            )
