"""Read the vehicle's telemetry out of a tlog (decoded once into columns, pymavlink's way).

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

Reading: ``common.tlogcols`` decodes the frames of the types above once, in file
order, into columns cached beside the tlog (``flight.tlog.columns.npz``, keyed by
the file's sha256: a changed tlog is decoded again, an unchanged one never). It
walks the file as pymavlink's tlog index does and checks each frame as
``MAVLink.decode`` does (CRC); ``decoder="pymavlink"`` takes the columns from
pymavlink itself (the reference, and the old path). Corrupt or truncated frames
are skipped and counted: ``bad_frames`` fail to decode (bad CRC),
``unreadable_frames`` are cut off by the end of the file (a crash while writing).
The counts cover the types the builder reads; the index skips over bytes that do
not start a frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from common import tlogcols
from common.errors import LogFormatError
from common.mav import LEG_M_NAME, SHADOW_NAME
from flightmath.geo import local_origin_offset

TELEMETRY_TYPES = ("LOCAL_POSITION_NED", "ATTITUDE", "RC_CHANNELS")
MISSION_TYPES = ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM")
#: Every type the reader decodes (the columns cached beside a tlog).
WANTED = TELEMETRY_TYPES + MISSION_TYPES + (
    "GPS_GLOBAL_ORIGIN", "DEBUG_VECT", "MANUAL_CONTROL", "NAMED_VALUE_FLOAT", "PARAM_VALUE",
)  # fmt: skip
#: The types decoded into the columns beside a tlog: the reader's, and STATUSTEXT for the
#: evaluation's failure reasons (``scoring.vehicle_alerts``), so one decode serves both.
COLUMNS = WANTED + ("STATUSTEXT",)
#: The fields the reader uses, per type (after the source system and component).
_FIELDS = {
    "LOCAL_POSITION_NED": ("time_boot_ms", "x", "y", "z", "vx", "vy", "vz"),
    "ATTITUDE": ("time_boot_ms", "roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed"),
    "RC_CHANNELS": ("time_boot_ms", "chan1_raw", "chan2_raw", "chan4_raw"),
    "MISSION_COUNT": ("count",),
    "MISSION_ITEM_INT": ("seq",),
    "MISSION_ITEM": ("seq",),
    "GPS_GLOBAL_ORIGIN": ("latitude", "longitude", "altitude"),
    "DEBUG_VECT": ("name", "time_usec", "x", "y", "z"),
    "MANUAL_CONTROL": ("x", "y", "r"),
    "NAMED_VALUE_FLOAT": ("name", "value"),
    "PARAM_VALUE": ("param_id", "param_value"),
}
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


def read_vehicle_log(
    path: str | Path,
    *,
    vehicle_system: int = 1,
    vehicle_component: int = 1,
    reset_backjump_s: float = 0.0,
    shadow_manual_sysid: int | None = None,
    decoder: str = "columns",
    cache: bool = True,
) -> VehicleLog:
    """Collect the vehicle's telemetry and mission from a tlog (see module docstring).
    ``decoder``: "columns" (``common.tlogcols``; ``cache``: through the file beside the
    tlog) or "pymavlink" (mavutil's index and ``MAVLink.decode``, never cached)."""
    path = Path(path)
    if not path.is_file():
        raise LogFormatError(f"{path}: no such log file")
    size = path.stat().st_size
    if size == 0:
        raise LogFormatError(f"{path}: log is empty")
    try:
        if decoder == "pymavlink":
            cols = tlogcols.TlogColumns(sha256=tlogcols.file_sha256(path), size_bytes=size,
                                        **tlogcols.pymavlink_columns(path, COLUMNS))  # fmt: skip
        else:
            cols = tlogcols.tlog_columns(path, COLUMNS, cache=cache)
    except Exception as exc:  # pymavlink raises bare exceptions on unreadable files
        raise LogFormatError(f"{path}: cannot read it as a tlog: {exc}") from exc
    return _vehicle_log(path, cols, (vehicle_system, vehicle_component),
                        reset_backjump_s * 1000.0, shadow_manual_sysid)  # fmt: skip


def _vehicle_log(path, cols, src, backjump_ms, shadow_manual_sysid) -> VehicleLog:
    """The ``VehicleLog`` of a tlog's columns: its frames in file order, one by one."""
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
    segments = [Segment()]
    seg = segments[0]
    last_att_ms = None  # the vehicle clock, as the companion tracks it
    items: dict[int, object] = {}
    mission_count = None
    ekf_origin = None
    leg_m = None
    params: dict[str, float] = {}
    complete_mission = None
    # Indexed as the columns' own types (a cache may hold more than the reader reads).
    types = cols.types
    mine = [t in _FIELDS for t in types]
    srcs = [cols.rows(t, ("_src_system", "_src_component")) if m else None
            for t, m in zip(types, mine, strict=True)]  # fmt: skip
    vals = [cols.rows(t, _FIELDS[t]) if m else None for t, m in zip(types, mine, strict=True)]
    _POS, _ATT = types.index("LOCAL_POSITION_NED"), types.index("ATTITUDE")
    # The events as a segment holds them: (ATTITUDE or POSITION, time_boot_ms, ...).
    vals[_ATT] = [(ATTITUDE, *v) for v in vals[_ATT]]
    vals[_POS] = [(POSITION, *v) for v in vals[_POS]]
    text = tlogcols.text
    for k, r in zip(cols.kind.tolist(), cols.row.tolist(), strict=True):
        if k < 0:
            counts["bad_frames" if k == tlogcols.BAD else "unreadable_frames"] += 1
            continue
        if not mine[k]:
            continue
        counts["messages_read"] += 1
        f = vals[k][r]
        if k == _ATT and srcs[k][r] == src:  # the bulk of a log first
            t_ms = f[1]
            if last_att_ms is not None and t_ms < last_att_ms:
                if last_att_ms - t_ms > backjump_ms:
                    seg = Segment()
                    segments.append(seg)
                else:
                    counts["out_of_order"] += 1
                    continue
            last_att_ms = t_ms
            counts["ATTITUDE"] += 1
            seg.events.append(f)
            continue
        mtype, (sysid, compid) = types[k], srcs[k][r]
        if (sysid, compid) != src:
            if mtype == "DEBUG_VECT" and text(f[0]) == SHADOW_NAME:
                counts["shadow_labels"] += 1
                seg.shadow_time_boot_ms.append(int(f[1] // 1000))
                seg.shadow_u.append((f[2], f[3], f[4]))
            elif (mtype == "MANUAL_CONTROL" and sysid == shadow_manual_sysid
                  and last_att_ms is not None):  # fmt: skip
                # A person following along on a joystick: MAVLink's MANUAL_CONTROL axes
                # (x forward = nose down, y right, r yaw right; +-1000) as sticks.
                counts["shadow_labels"] += 1
                seg.shadow_time_boot_ms.append(last_att_ms)
                seg.shadow_u.append((f[1] / 1000.0, -f[0] / 1000.0, f[2] / 1000.0))
            elif mtype == "NAMED_VALUE_FLOAT" and text(f[0]) == LEG_M_NAME:
                leg_m = float(f[1])
            else:
                counts["other_source"] += 1
        elif k == _POS:
            counts[mtype] += 1
            seg.events.append(f)
        elif mtype == "RC_CHANNELS":
            counts[mtype] += 1
            seg.rc_time_boot_ms.append(f[0])
            seg.rc_pwm_us.append(f[1:])
        elif mtype == "PARAM_VALUE":
            params[text(f[0])] = float(f[1])
        elif mtype == "MISSION_COUNT":
            mission_count, items = f[0], {}
        elif mtype in MISSION_TYPES:
            if mission_count is not None and 0 <= f[0] < mission_count:
                items[f[0]] = _message(cols, mtype, r)
                if len(items) == mission_count:
                    complete_mission = [items[i] for i in range(mission_count)]
        elif mtype == "GPS_GLOBAL_ORIGIN":
            ekf_origin = (f[0] / 1e7, f[1] / 1e7, f[2] / 1000.0)
        # DEBUG_VECT, MANUAL_CONTROL, NAMED_VALUE_FLOAT from the vehicle: not telemetry
    counts["messages_indexed"] = cols.n_indexed
    counts["truncated_tail_bytes"] = cols.tail_bytes
    counts["unreadable_frames"] += 1 if cols.tail_bytes > 0 else 0
    segments = [s for s in segments if s.events or s.rc_time_boot_ms or s.shadow_time_boot_ms]
    return VehicleLog(
        path=path,
        sha256=cols.sha256,
        size_bytes=cols.size_bytes,
        segments=segments,
        mission_items=complete_mission,
        counts=counts,
        ekf_origin=ekf_origin,
        leg_m=leg_m,
        params=params,
    )


def _message(cols, mtype: str, row: int):
    """Row ``row`` of ``mtype`` as the pymavlink message it was (mission items)."""
    cls = mavlink.mavlink_map[getattr(mavlink, f"MAVLINK_MSG_ID_{mtype}")]
    t = cols.tables[mtype]
    return cls(*[t[f][row].tolist() for f in cls.fieldnames])


def require_telemetry(log: VehicleLog, *, vehicle_system: int) -> None:
    """LogFormatError naming the first message the dataset needs but the log lacks."""
    for mtype in TELEMETRY_TYPES:
        if log.counts[mtype] == 0:
            raise LogFormatError(
                f"{log.path}: no {mtype} from vehicle system {vehicle_system} "
                f"({log.counts['messages_read']} messages read, "
                f"{log.counts['other_source']} from other sources)"
            )
