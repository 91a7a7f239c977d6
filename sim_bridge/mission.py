"""Mission protocol, vehicle side (MAVLINK.md "Mission protocol").

Upload: MISSION_COUNT -> MISSION_REQUEST_INT(seq) ... -> MISSION_ACK ACCEPTED.
A wrong sequence number is answered with MISSION_ACK INVALID_SEQUENCE and the
transfer keeps waiting for the right item; after ``rerequest_s`` of silence
the item is requested again; after ``cancel_s`` the transfer is abandoned with
MISSION_ACK OPERATION_CANCELLED and the old mission kept. Download:
MISSION_REQUEST_LIST -> MISSION_COUNT, MISSION_REQUEST_INT / MISSION_REQUEST
-> MISSION_ITEM_INT / MISSION_ITEM. Items are stored and served; the bridge
does not fly them. Protocol timers are wall-clock (they belong to the link).

As on ArduPlane (``AP_Mission::read_cmd_from_storage``), item 0 is always served
as the vehicle's home -- where it armed, which for the bridge is the point on the
ground below the episode's start -- whatever was uploaded as item 0, and a vehicle
with no mission still reports one item (home).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from .counters import Rejects

log = logging.getLogger("sim_bridge.mission")
M = mavlink2
MAX_ITEMS = 1000
_MISSION = M.MAV_MISSION_TYPE_MISSION


@dataclass
class _Upload:
    peer: object
    sysid: int
    compid: int
    count: int
    items: list
    last_rx_s: float
    last_req_s: float


class MissionStore:
    """The stored mission and at most one upload in progress."""

    def __init__(
        self,
        *,
        rejects: Rejects,
        send_to: Callable[[object, object], None],
        vehicle_sysid: int = 1,
        rerequest_s: float = 1.0,
        cancel_s: float = 8.0,
    ) -> None:
        self.rejects = rejects
        self.send_to = send_to
        self.sysid = vehicle_sysid
        self.rerequest_s = rerequest_s
        self.cancel_s = cancel_s
        self.items: list = []
        self.upload: _Upload | None = None
        self.generation = 0
        self.home: tuple[float, float, float] | None = None
        """(lat deg, lon deg, alt m MSL) served as item 0; None: item 0 as uploaded."""

    def set_home(self, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        self.home = (float(lat_deg), float(lon_deg), float(alt_m))

    def preload(self, items: list) -> None:
        self.items = [self._normalise(it, i) for i, it in enumerate(items)]
        self.generation += 1

    # -- dispatch -----------------------------------------------------------
    def handle(self, m, peer) -> bool:
        """Handle a mission message; False if ``m`` is not one."""
        t = m.get_type()
        fn = {
            "MISSION_COUNT": self._on_count,
            "MISSION_ITEM_INT": self._on_item,
            "MISSION_ITEM": self._on_item,
            "MISSION_REQUEST_LIST": self._on_request_list,
            "MISSION_REQUEST_INT": self._on_request,
            "MISSION_REQUEST": self._on_request,
            "MISSION_CLEAR_ALL": self._on_clear,
            "MISSION_ACK": lambda m, p: None,
        }.get(t)
        if fn is None:
            return False
        if getattr(m, "target_system", self.sysid) not in (self.sysid, 0):
            return True  # for another vehicle on the same link
        fn(m, peer)
        return True

    def poll(self) -> None:
        """Re-request after silence, cancel after the deadline."""
        up = self.upload
        if up is None:
            return
        now = time.monotonic()
        if now - up.last_rx_s > self.cancel_s:
            log.warning(
                "mission upload from %d cancelled: no item %d for %.0f s",
                up.sysid,
                len(up.items),
                self.cancel_s,
            )
            self.rejects.add("mission_timeout")
            self._ack(up.peer, up.sysid, up.compid, M.MAV_MISSION_OPERATION_CANCELLED)
            self.upload = None
        elif now - up.last_req_s > self.rerequest_s:
            self._request(up, now)

    # -- upload -------------------------------------------------------------
    def _on_count(self, m, peer) -> None:
        src = (m.get_srcSystem(), m.get_srcComponent())
        if getattr(m, "mission_type", _MISSION) != _MISSION:
            self.rejects.add("mission_unsupported")
            self._ack(peer, *src, M.MAV_MISSION_UNSUPPORTED, m.mission_type)
            return
        if m.count > MAX_ITEMS:
            self.rejects.add("mission_bad_item")
            self._ack(peer, *src, M.MAV_MISSION_NO_SPACE)
            return
        if m.count == 0:
            self.items, self.upload = [], None
            self.generation += 1
            self._ack(peer, *src, M.MAV_MISSION_ACCEPTED)
            return
        now = time.monotonic()
        if self.upload is not None and self.upload.sysid != src[0]:
            log.info("mission upload from %d replaces one from %d", src[0], self.upload.sysid)
        self.upload = _Upload(peer, src[0], src[1], m.count, [], now, 0.0)
        self._request(self.upload, now)

    def _on_item(self, m, peer) -> None:
        up = self.upload
        src = (m.get_srcSystem(), m.get_srcComponent())
        if up is None or up.sysid != src[0]:
            # ArduPilot: an item with no upload in progress is an error
            self.rejects.add("mission_bad_sequence")
            self._ack(peer, *src, M.MAV_MISSION_INVALID_SEQUENCE)
            return
        now = time.monotonic()
        up.last_rx_s = now
        if m.seq != len(up.items):
            self.rejects.add("mission_bad_sequence")
            self._ack(peer, *src, M.MAV_MISSION_INVALID_SEQUENCE)
            self._request(up, now)
            return
        if not self._valid(m):
            self.rejects.add("mission_bad_item")
            self._ack(peer, *src, M.MAV_MISSION_INVALID)
            self.upload = None
            return
        up.items.append(self._normalise(m, m.seq))
        if len(up.items) == up.count:
            self.items = up.items
            self.generation += 1
            self.upload = None
            log.info("mission of %d items uploaded by system %d", len(self.items), src[0])
            self._ack(peer, *src, M.MAV_MISSION_ACCEPTED)
        else:
            self._request(up, now)

    def _request(self, up: _Upload, now: float) -> None:
        up.last_req_s = now
        self.send_to(
            M.MAVLink_mission_request_int_message(up.sysid, up.compid, len(up.items), _MISSION),
            up.peer,
        )

    # -- download -----------------------------------------------------------
    def _on_request_list(self, m, peer) -> None:
        mtype = getattr(m, "mission_type", _MISSION)
        n = self._count() if mtype == _MISSION else 0
        self.send_to(
            M.MAVLink_mission_count_message(m.get_srcSystem(), m.get_srcComponent(), n, mtype),
            peer,
        )

    def _on_request(self, m, peer) -> None:
        src = (m.get_srcSystem(), m.get_srcComponent())
        if getattr(m, "mission_type", _MISSION) != _MISSION or not 0 <= m.seq < self._count():
            self.rejects.add("mission_bad_sequence")
            self._ack(peer, *src, M.MAV_MISSION_INVALID_SEQUENCE)
            return
        it = self.item(m.seq)
        if m.get_type() == "MISSION_REQUEST":  # the old float form
            out = M.MAVLink_mission_item_message(
                src[0], src[1], it.seq, it.frame, it.command, 0, it.autocontinue,
                it.param1, it.param2, it.param3, it.param4,
                it.x / 1e7 if _is_global(it.frame) else float(it.x),
                it.y / 1e7 if _is_global(it.frame) else float(it.y),
                it.z, _MISSION,
            )  # fmt: skip
        else:
            out = M.MAVLink_mission_item_int_message(
                src[0], src[1], it.seq, it.frame, it.command, 0, it.autocontinue,
                it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, _MISSION,
            )  # fmt: skip
        self.send_to(out, peer)

    def _on_clear(self, m, peer) -> None:
        self.items, self.upload = [], None
        self.generation += 1
        self._ack(peer, m.get_srcSystem(), m.get_srcComponent(), M.MAV_MISSION_ACCEPTED)

    # -- helpers ------------------------------------------------------------
    def _count(self) -> int:
        return max(len(self.items), 1) if self.home is not None else len(self.items)

    def item(self, seq: int):
        """Item ``seq`` as served: item 0 is home once the vehicle has one."""
        if seq == 0 and self.home is not None:
            lat, lon, alt = self.home
            return M.MAVLink_mission_item_int_message(
                0, 0, 0, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_NAV_WAYPOINT, 0, 1,
                0, 0, 0, 0, int(round(lat * 1e7)), int(round(lon * 1e7)), alt, _MISSION,
            )  # fmt: skip
        return self.items[seq]

    def _ack(self, peer, sysid: int, compid: int, result: int, mtype: int = _MISSION) -> None:
        self.send_to(M.MAVLink_mission_ack_message(sysid, compid, result, mtype), peer)

    @staticmethod
    def _valid(m) -> bool:
        vals = (m.param1, m.param2, m.param3, m.param4, m.z, float(m.x), float(m.y))
        if not all(math.isfinite(v) for v in vals):  # NaN / inf anywhere
            return False
        if m.get_type() != "MISSION_ITEM_INT" and max(abs(m.x), abs(m.y)) * 1e7 >= 2**31:
            return False  # would not fit the int32 degE7 form it is stored in
        if m.command == M.MAV_CMD_NAV_WAYPOINT and _is_global(m.frame):
            lat, lon = (m.x, m.y) if m.get_type() == "MISSION_ITEM_INT" else (m.x * 1e7, m.y * 1e7)
            return abs(lat) <= 90e7 and abs(lon) <= 180e7
        return True

    @staticmethod
    def _normalise(m, seq: int):
        """Store everything as MISSION_ITEM_INT (degE7 for global frames)."""
        if m.get_type() == "MISSION_ITEM_INT":
            x, y = m.x, m.y
        elif _is_global(m.frame):
            x, y = int(round(m.x * 1e7)), int(round(m.y * 1e7))
        else:
            x, y = int(m.x), int(m.y)
        return M.MAVLink_mission_item_int_message(
            0, 0, seq, m.frame, m.command, 0, m.autocontinue,
            m.param1, m.param2, m.param3, m.param4, x, y, m.z, _MISSION,
        )  # fmt: skip


def _is_global(frame: int) -> bool:
    return frame in (
        M.MAV_FRAME_GLOBAL,
        M.MAV_FRAME_GLOBAL_INT,
        M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
        M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    )
