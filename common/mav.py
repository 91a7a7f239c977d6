"""A thin adapter over pymavlink used by the companion and the recorder.

Everything on the wire is encoded and decoded by pymavlink; this module only
collects the few exchanges the project needs (connect, heartbeat wait, mission
transfer, rate requests, signing) behind small typed functions.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from flightmath.mission import MissionWaypoints

from .errors import LinkError

os.environ.setdefault("MAVLINK20", "1")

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


def items_to_mission(items: list) -> MissionWaypoints:
    """Inverse of ``mission_to_items`` for items received from a vehicle.

    Accepts MISSION_ITEM_INT or the older MISSION_ITEM. Seq 0 is home. A
    DO_JUMP to seq 1 marks the track closed; other commands are ignored.
    """
    if not items:
        raise LinkError("mission is empty: no home item")

    def latlon(it):
        if it.get_type() == "MISSION_ITEM_INT":
            return it.x / 1e7, it.y / 1e7
        return float(it.x), float(it.y)

    home_lat, home_lon = latlon(items[0])
    wps, closed = [], False
    for it in items[1:]:
        if it.command == mavlink2.MAV_CMD_NAV_WAYPOINT:
            lat, lon = latlon(it)
            wps.append((lat, lon, float(it.z)))
        elif it.command == mavlink2.MAV_CMD_DO_JUMP and int(it.param1) == 1:
            closed = True
    return MissionWaypoints(home_lat, home_lon, tuple(wps), closed)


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
