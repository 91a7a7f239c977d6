"""Read the vehicle's telemetry out of a tlog (pymavlink does all the decoding).

Only messages from the vehicle (system 1, component 1 by default) are used:
LOCAL_POSITION_NED, ATTITUDE and RC_CHANNELS, in arrival order, and the
mission (MISSION_COUNT / MISSION_ITEM_INT seq 0..N-1) as it was downloaded by
the recorder or the companion while logging.

The vehicle clock is ``time_boot_ms`` (simulation time on the bridge). When the
ATTITUDE stream's time goes back (by more than ``reset_backjump_s``; default 0)
the vehicle was reset (a new episode): a new *segment* starts there, and each
segment is rebuilt with a fresh ``StatePipeline``. This is exactly the
companion's rule (it starts a new episode on that ATTITUDE), so the position
sample that precedes it goes to the old pipeline, as it did live.

pymavlink's robust parser skips corrupt or truncated frames; they are counted:
``bad_frames`` are frames it returned as BAD_DATA (bad CRC, bad length),
``unreadable_frames`` frames its index found but could not decode (a truncated
tail, a frame swallowed by an earlier corrupt one). The counts cover the
message types the builder reads (pymavlink's tlog reader jumps over others).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

from pymavlink import mavutil

from common.errors import LogFormatError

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
    # pymavlink's tlog reader jumps straight to the wanted types (and always
    # decodes HEARTBEAT and PARAM_VALUE), so ask for those too to count them.
    wanted = set(TELEMETRY_TYPES) | set(MISSION_TYPES) | {"HEARTBEAT", "PARAM_VALUE", "BAD_DATA"}
    indexed = getattr(conn, "counts", None)
    id_of = getattr(conn, "name_to_id", {})
    n_indexed_all = int(getattr(conn, "_count", 0))
    n_indexed_wanted = sum(indexed.get(id_of[t], 0) for t in wanted if t in id_of) if indexed else 0

    counts = dict.fromkeys(
        ("messages_read", "bad_frames", "other_source", "out_of_order") + TELEMETRY_TYPES, 0
    )
    backjump_ms = reset_backjump_s * 1000.0
    segments = [Segment()]
    seg = segments[0]
    last_att_ms = None  # the vehicle clock, as the companion tracks it
    items: dict[int, object] = {}
    mission_count = None
    complete_mission = None
    src = (vehicle_system, vehicle_component)
    recv = conn.recv_match
    try:
        while True:
            msg = recv(type=wanted)
            if msg is None:
                break
            mtype = msg.get_type()
            if mtype == "BAD_DATA":
                counts["bad_frames"] += 1
                continue
            counts["messages_read"] += 1
            if (msg.get_srcSystem(), msg.get_srcComponent()) != src:
                counts["other_source"] += 1
                continue
            if mtype == "HEARTBEAT" or mtype == "PARAM_VALUE":
                continue
            if mtype in MISSION_TYPES:
                if mtype == "MISSION_COUNT":
                    mission_count, items = msg.count, {}
                elif mission_count is not None and 0 <= msg.seq < mission_count:
                    items[msg.seq] = msg
                    if len(items) == mission_count:
                        complete_mission = [items[i] for i in range(mission_count)]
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
    finally:
        conn.close()
    counts["messages_indexed"] = n_indexed_all
    counts["truncated_tail_bytes"] = tail
    counts["unreadable_frames"] = max(
        0, n_indexed_wanted - counts["messages_read"] - counts["bad_frames"]
    ) + (1 if tail > 0 else 0)
    segments = [s for s in segments if s.events or s.rc_time_boot_ms]
    return VehicleLog(
        path=path,
        sha256=file_sha256(path),
        size_bytes=size,
        segments=segments,
        mission_items=complete_mission,
        counts=counts,
    )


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
