"""A thin adapter over pymavlink used by the companion and the recorder.

Everything on the wire is encoded and decoded by pymavlink; this module only
collects the few exchanges the project needs (connect, heartbeat wait, mission
transfer, rate requests, signing) behind small typed functions.
"""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from flightmath.mission import MissionWaypoints

from .errors import LinkError

os.environ.setdefault("MAVLINK20", "1")

log = logging.getLogger("common.mav")
mav = mavlink2
VEHICLE_SYSID = 1
VEHICLE_COMPID = mavlink2.MAV_COMP_ID_AUTOPILOT1
GCS_SYSID = 255


def connect(
    device: str,
    *,
    source_system: int = GCS_SYSID,
    source_component: int = mavlink2.MAV_COMP_ID_MISSIONPLANNER,
    signing_key: bytes | None = None,
    link_id: int = 0,
):
    """Open a pymavlink connection (udp:, udpin:, udpout:, tcp:, serial, or a .tlog)."""
    try:
        conn = mavutil.mavlink_connection(
            device,
            source_system=source_system,
            source_component=source_component,
            dialect="ardupilotmega",
        )
    except Exception as exc:  # pymavlink raises bare OSError / ValueError / socket errors
        raise LinkError(f"cannot open MAVLink connection {device!r}: {exc}") from exc
    if signing_key is not None:
        conn.setup_signing(signing_key, sign_outgoing=True, link_id=link_id)
    return conn


def load_signing_key(path: str | Path) -> bytes:
    """A 32-byte MAVLink 2 signing key: raw 32 bytes, or 64 hex characters."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise LinkError(f"{p}: cannot read signing key: {exc.strerror or exc}") from exc
    if len(raw) == 32:
        return raw
    text = raw.decode("ascii", "replace").strip()
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != 32:
        raise LinkError(f"{p}: signing key must be 32 raw bytes or 64 hex characters")
    return key


def wait_heartbeat(conn, *, timeout_s: float, system_id: int = VEHICLE_SYSID):
    """The first HEARTBEAT from ``system_id`` (ignoring other peers), or LinkError."""
    deadline = time.monotonic() + timeout_s
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            raise LinkError(f"no HEARTBEAT from system {system_id} within {timeout_s:g} s")
        msg = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=min(left, 0.5))
        if msg is not None and msg.get_srcSystem() == system_id:
            conn.target_system = system_id
            conn.target_component = msg.get_srcComponent()
            return msg


# ---------------------------------------------------------------------------
# Mission items (MAVLINK.md "Mission protocol")
# ---------------------------------------------------------------------------


def mission_to_items(mission: MissionWaypoints, target_system: int, target_component: int) -> list:
    """MISSION_ITEM_INT messages: home, the waypoints, and DO_JUMP for a closed track."""
    items = []

    def item(seq, command, frame, lat, lon, alt, p1=0.0, p2=0.0):
        return mavlink2.MAVLink_mission_item_int_message(
            target_system, target_component, seq, frame, command, 0, 1,
            p1, p2, 0.0, 0.0, int(round(lat * 1e7)), int(round(lon * 1e7)), float(alt),
            mavlink2.MAV_MISSION_TYPE_MISSION,
        )  # fmt: skip

    glob = mavlink2.MAV_FRAME_GLOBAL_INT
    nav = mavlink2.MAV_CMD_NAV_WAYPOINT
    items.append(item(0, nav, glob, mission.home_lat_deg, mission.home_lon_deg, 0.0))
    for lat, lon, alt in mission.waypoints_lla:
        items.append(item(len(items), nav, glob, lat, lon, alt))
    if mission.closed:
        items.append(
            item(len(items), mavlink2.MAV_CMD_DO_JUMP, mavlink2.MAV_FRAME_MISSION, 0, 0, 0, 1, -1)
        )
    return items


#: Altitude frames of a mission item: absolute (MSL) or relative to home.
_ABSOLUTE_FRAMES = (mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_FRAME_GLOBAL_INT)
_RELATIVE_FRAMES = (
    mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
)
_TERRAIN_FRAMES = (
    mavlink2.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    mavlink2.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
)
#: How many times an endless DO_JUMP loop that does not start at the first waypoint is
#: unrolled into an open track (a lead-in cannot be flown as a closed track).
UNROLLED_LOOPS = 20


def items_to_mission(items: list, *, unrolled_loops: int = UNROLLED_LOOPS) -> MissionWaypoints:
    """The track a vehicle's mission describes (MISSION_ITEM_INT or the older MISSION_ITEM).

    As ArduPlane serves a mission (docs/companion.md, "Missions from the vehicle"):

    - seq 0 is the vehicle's home (where it armed), absolute altitude;
    - NAV_WAYPOINT items are the track's waypoints; their altitude frame is honoured:
      GLOBAL(_INT) is above mean sea level, GLOBAL_RELATIVE_ALT(_INT) is above home;
      terrain frames are refused (bcpilot has no terrain model), as is any other frame;
    - every other NAV command (NAV_TAKEOFF, loiters, NAV_LAND ...) and DO command is
      skipped, with a log line;
    - DO_JUMP (param1 = target seq, param2 = repeat count, -1 = for ever) is followed as
      ArduPilot's mission sequencer does: an endless jump back to the first waypoint makes
      the track closed (laps); any other jump is unrolled into an open track (finite
      repeats exactly, an endless loop with a lead-in ``unrolled_loops`` times).
    """
    if not items:
        raise LinkError("mission is empty: no home item")
    items = sorted(items, key=lambda it: it.seq)

    def latlon(it):
        if it.get_type() == "MISSION_ITEM_INT":
            return it.x / 1e7, it.y / 1e7
        return float(it.x), float(it.y)

    home_lat, home_lon = latlon(items[0])
    home_alt = float(items[0].z) if items[0].frame in _ABSOLUTE_FRAMES else 0.0

    def altitude_msl(it) -> float:
        if it.frame in _ABSOLUTE_FRAMES:
            return float(it.z)
        if it.frame in _RELATIVE_FRAMES:
            return float(it.z) + home_alt
        if it.frame in _TERRAIN_FRAMES:
            raise LinkError(
                f"mission item {it.seq}: altitude frame {_frame_name(it.frame)} (above terrain) "
                "is not supported; upload the mission with absolute (GLOBAL) or relative-to-home "
                "(GLOBAL_RELATIVE_ALT) altitudes"
            )
        raise LinkError(
            f"mission item {it.seq}: frame {_frame_name(it.frame)} is not a global frame; "
            "waypoints need latitude/longitude (GLOBAL or GLOBAL_RELATIVE_ALT)"
        )

    by_seq = {it.seq: it for it in items}
    skipped: dict[str, int] = {}
    route: list[int] = []  # seqs of NAV_WAYPOINT items, in flying order
    jumps_left: dict[int, int] = {}
    closed = False
    seq, limit = 1, max(len(items), 1) * (unrolled_loops + 2) * 2
    while seq in by_seq and len(route) < limit:
        it = by_seq[seq]
        if it.command == mavlink2.MAV_CMD_NAV_WAYPOINT:
            route.append(seq)
            seq += 1
            continue
        if it.command == mavlink2.MAV_CMD_DO_JUMP:
            target, repeat = int(it.param1), int(it.param2)
            if target not in by_seq or target < 1:
                raise LinkError(
                    f"mission item {seq}: DO_JUMP to seq {target}, which does not exist"
                )
            first_wp = _first_waypoint_at_or_after(by_seq, 1)
            if repeat < 0 and route and _first_waypoint_at_or_after(by_seq, target) == first_wp \
                    and route[0] == first_wp and seq not in jumps_left:  # fmt: skip
                closed = True  # an endless loop over the whole track: laps
                break
            left = jumps_left.setdefault(seq, unrolled_loops if repeat < 0 else repeat)
            if left > 0:
                jumps_left[seq] = left - 1
                seq = target
            else:
                seq += 1
            continue
        name = mavlink2.enums["MAV_CMD"].get(it.command)
        key = name.name if name is not None else str(it.command)
        skipped[key] = skipped.get(key, 0) + 1
        seq += 1
    for key, n in skipped.items():
        log.info("mission: skipped %d %s item(s): only NAV_WAYPOINT items are flown", n, key)
    if jumps_left and not closed:
        log.info("mission: DO_JUMP unrolled into an open track of %d waypoints", len(route))
    wps = tuple((*latlon(by_seq[s]), altitude_msl(by_seq[s])) for s in route)
    return MissionWaypoints(home_lat, home_lon, wps, closed, home_alt_m=home_alt)


def _first_waypoint_at_or_after(by_seq: dict, seq: int) -> int | None:
    for s in sorted(by_seq):
        if s >= seq and by_seq[s].command == mavlink2.MAV_CMD_NAV_WAYPOINT:
            return s
    return None


def _frame_name(frame: int) -> str:
    e = mavlink2.enums["MAV_FRAME"].get(frame)
    return e.name if e is not None else str(frame)


def download_mission(conn, *, timeout_s: float = 10.0, retries: int = 3) -> list:
    """Fetch the vehicle's mission (MISSION_REQUEST_LIST ... MISSION_ACK); returns items.

    Re-requests an item after 1 s of silence, gives up after ``timeout_s``.
    Other messages arriving meanwhile are returned by ``conn`` as usual and
    dropped here, so call this before starting a control loop.
    """
    ts, tc = conn.target_system, conn.target_component
    mtype = mavlink2.MAV_MISSION_TYPE_MISSION
    deadline = time.monotonic() + timeout_s
    conn.mav.mission_request_list_send(ts, tc, mtype)
    count = None
    for _ in range(retries * 10):
        msg = conn.recv_match(type="MISSION_COUNT", blocking=True, timeout=1.0)
        if msg is not None and msg.get_srcSystem() == ts:
            count = msg.count
            break
        if time.monotonic() > deadline:
            break
        conn.mav.mission_request_list_send(ts, tc, mtype)
    if count is None:
        raise LinkError(f"vehicle {ts} did not answer MISSION_REQUEST_LIST within {timeout_s:g} s")
    items: list = []
    while len(items) < count:
        if time.monotonic() > deadline:
            raise LinkError(f"mission download timed out at item {len(items)} of {count}")
        conn.mav.mission_request_int_send(ts, tc, len(items), mtype)
        msg = conn.recv_match(type=["MISSION_ITEM_INT", "MISSION_ITEM"], blocking=True, timeout=1.0)
        if msg is None or msg.get_srcSystem() != ts:
            continue
        if msg.seq == len(items):
            items.append(msg)
    conn.mav.mission_ack_send(ts, tc, mavlink2.MAV_MISSION_ACCEPTED, mtype)
    return items


def upload_mission(conn, items: list, *, timeout_s: float = 10.0) -> int:
    """Send items with the upload handshake; returns the MISSION_ACK result code."""
    ts, tc = conn.target_system, conn.target_component
    mtype = mavlink2.MAV_MISSION_TYPE_MISSION
    conn.mav.mission_count_send(ts, tc, len(items), mtype)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = conn.recv_match(
            type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
            blocking=True,
            timeout=1.0,
        )
        if msg is None or msg.get_srcSystem() != ts:
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        it = items[msg.seq]
        it.target_system, it.target_component = ts, tc
        conn.mav.send(it)
    raise LinkError(f"mission upload to vehicle {ts} timed out")


def set_message_interval(conn, msg_id: int, rate_hz: float) -> None:
    """MAV_CMD_SET_MESSAGE_INTERVAL (interval in microseconds; rate 0 -> stop)."""
    interval_us = int(1e6 / rate_hz) if rate_hz > 0 else -1
    conn.mav.command_long_send(
        conn.target_system, conn.target_component,
        mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, interval_us, 0, 0, 0, 0, 0,
    )  # fmt: skip


# ---------------------------------------------------------------------------
# Shadow-pilot labels (DAgger): what a second pilot would have commanded
# ---------------------------------------------------------------------------

#: DEBUG_VECT.name of a shadow pilot's would-be sticks (docs/companion.md, "Shadow pilot").
SHADOW_NAME = "SHADOW"


def shadow_message(time_boot_ms: int, u) -> mavlink2.MAVLink_debug_vect_message:
    """DEBUG_VECT ``SHADOW``: x, y, z = aileron, elevator, rudder in [-1, 1] that the shadow
    pilot would command for the frame stamped ``time_boot_ms`` (time_usec = ms * 1000)."""
    return mavlink2.MAVLink_debug_vect_message(
        SHADOW_NAME.encode(), int(time_boot_ms) * 1000, float(u[0]), float(u[1]), float(u[2])
    )


def is_shadow(msg) -> bool:
    """True for a shadow pilot's DEBUG_VECT (any sender; the caller checks who sent it)."""
    if msg.get_type() != "DEBUG_VECT":
        return False
    name = msg.name.decode(errors="replace") if isinstance(msg.name, bytes) else str(msg.name)
    return name.rstrip("\x00") == SHADOW_NAME


# ---------------------------------------------------------------------------
# The companion's own record of what it flew with (in its tlog)
# ---------------------------------------------------------------------------

#: NAMED_VALUE_FLOAT.name of the leg length d (m) the companion's state uses (eq. 11):
#: a downloaded mission cannot say it, so the dataset builder reads it from here.
LEG_M_NAME = "BC_LEG_M"


def leg_m_message(time_boot_ms: int, leg_m: float) -> mavlink2.MAVLink_named_value_float_message:
    """NAMED_VALUE_FLOAT ``BC_LEG_M``: the leg length d in metres."""
    return mavlink2.MAVLink_named_value_float_message(
        int(time_boot_ms), LEG_M_NAME.encode(), float(leg_m)
    )
