"""The companion's side of the MAVLink link (all encoding by pymavlink via common.mav).

Connection strings are pymavlink's, with one project rule for ``udp:``:
pymavlink reads ``udp:HOST:PORT`` as *listen*, but a user who types
``--connect udp:127.0.0.1:14550`` almost always has a vehicle (the bridge,
SITL behind MAVProxy's ``--out``... ) *listening* there. So ``udp:`` with a
concrete host means ``udpout:`` (we send first: our HEARTBEAT introduces us),
and ``udp:`` with a wildcard host (``0.0.0.0``) means ``udpin:`` (listen for
a vehicle that pushes telemetry to us). ``udpin:``/``udpout:`` are never
rewritten.
"""

from __future__ import annotations

import collections
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink import mavutil

from common import mav as cmav
from common import mavcodec
from common.errors import LinkClosedError, LinkError
from common.plane_modes import MODE_MANUAL, mode_name
from common.tlog import TlogWriter
from flightmath.sticks import (
    OVERRIDE_IGNORE,
    OVERRIDE_RELEASE,
    PWM_MAX_US,
    PWM_MIN_US,
    RcCalibration,
)

from .config import LinkConfig

log = logging.getLogger("companion.link")
M = cmav.mav

#: Which ArduPilot stream group carries each message (MAVLINK.md "Telemetry").
STREAM_GROUP = {
    "ATTITUDE": M.MAV_DATA_STREAM_EXTRA1,
    "LOCAL_POSITION_NED": M.MAV_DATA_STREAM_POSITION,
    "GLOBAL_POSITION_INT": M.MAV_DATA_STREAM_POSITION,
    "RC_CHANNELS": M.MAV_DATA_STREAM_RC_CHANNELS,
    "SERVO_OUTPUT_RAW": M.MAV_DATA_STREAM_RC_CHANNELS,
    "VFR_HUD": M.MAV_DATA_STREAM_EXTRA2,
    "SYS_STATUS": M.MAV_DATA_STREAM_EXTENDED_STATUS,
    "SYSTEM_TIME": M.MAV_DATA_STREAM_EXTRA3,
}
_WILDCARD_HOSTS = ("", "0.0.0.0", "::")


def resolve_connection(device: str) -> str:
    """The pymavlink connection string for a ``--connect`` value (see module docstring)."""
    if device.startswith("udp:"):
        host = device[4:].rsplit(":", 1)[0]
        return ("udpin:" if host in _WILDCARD_HOSTS else "udpout:") + device[4:]
    return device


def open_link(device: str, cfg: LinkConfig):
    """Open the connection as (source_system, source_component), signed if configured."""
    resolved = resolve_connection(device)
    if resolved != device:
        log.info("connection %s -> %s (see `python -m companion --help`)", device, resolved)
    key = cmav.load_signing_key(_expand(cfg.signing_key_file)) if cfg.signing_key_file else None
    conn = cmav.connect(
        resolved,
        source_system=cfg.source_system,
        source_component=cfg.source_component,
        signing_key=key,
    )
    conn.target_system = cfg.vehicle_system
    conn.target_component = cmav.VEHICLE_COMPID
    closed_is_link_loss(conn)
    return conn


def closed_is_link_loss(conn) -> None:
    """A stream link (tcp:, uds:, tcpin:) that the vehicle closes raises LinkClosedError once.

    pymavlink's own handlers print "EOF on TCP socket" and return; the closed socket stays
    readable, so a receive loop would spin on it (106,944 lines in 1.8 s against a SITL
    that died). ``tcpin:`` returns empty reads at EOF without a word, and spins the same.
    Here the first EOF or reset marks ``conn.link_closed`` with the reason and raises; a
    write after that raises too instead of going to a dead socket."""
    if not isinstance(conn, (mavutil.mavtcp, mavutil.mavtcpin)):  # mavuds is a mavtcp
        return
    conn.link_closed = None

    def closed(why: str):
        def handler() -> None:
            conn.link_closed = why
            raise LinkClosedError(f"the vehicle closed the link {conn.address}: {why}")

        return handler

    if isinstance(conn, mavutil.mavtcpin):
        recv = conn.recv

        def watched_recv(n=None):
            connected = conn.port is not None
            data = recv(n)
            if connected and conn.port is None:  # pymavlink closed it on a socket error
                closed("connection reset by peer")()
            if connected and isinstance(data, bytes) and not data:  # b"": EOF ("" is EAGAIN)
                closed("end of stream (EOF)")()
            return data

        conn.recv = watched_recv
    else:
        conn.handle_eof = closed("end of stream (EOF)")
        conn.handle_disconnect = closed("connection reset by peer")
    write = conn.write

    def guarded_write(buf) -> None:
        if conn.link_closed is not None:
            raise LinkClosedError(f"link closed ({conn.link_closed}): not sent")
        write(buf)

    conn.write = guarded_write


def link_closed(conn) -> str | None:
    """Why the vehicle closed this link, or None while it is open (always None for UDP)."""
    return getattr(conn, "link_closed", None)


def _expand(path: str) -> str:
    import os

    return os.path.expanduser(path)


class MessageReader:
    """The control loop's receive path: ``conn.recv_match(blocking=True, timeout=...)``
    without mavutil's per-message bookkeeping (issue 18).

    One read of the connection's own transport (``conn.recv``: a datagram on UDP, with
    its client and EOF handling) is parsed in one go as pymavlink's MAVLink object parses
    it (``parse_buffer``; ``common.mavcodec``, held equal to it), and each message goes to the connection's ``message_hooks`` (the
    recorder) in order, as ``post_message`` would. What is left out is what the loop never
    reads: the per-system message tables, packet-loss counts and timestamps. Kept: the
    signing link-id adoption. pymavlink stays the codec: the messages are its objects, and
    the parser state is ``conn.mav``'s, shared with ``recv_match`` before and after.
    ``tests/companion/test_link.py`` holds the two paths equal message for message."""

    def __init__(self, conn) -> None:
        self.conn = conn
        self._pending: collections.deque = collections.deque()

    def recv(self, timeout_s: float):
        """The next message, or None when none arrives within ``timeout_s``."""
        if self._pending:
            return self._pending.popleft()
        conn = self.conn
        msgs = self._read()
        if msgs is None and conn.select(timeout_s):
            msgs = self._read()
        if not msgs:
            return None
        self._pending.extend(msgs[1:])
        return msgs[0]

    def _read(self) -> list | None:
        conn = self.conn
        data = conn.recv()
        if not data:
            return None
        if conn.first_byte:
            conn.auto_mavlink_version(data)
        msgs = mavcodec.parse_buffer(conn.mav, data)
        if msgs:
            for m in msgs:
                for hook in conn.message_hooks:
                    hook(conn, m)
                if m.get_signed() and conn.mav.signing.link_id == 0:
                    self._adopt_link_id(m)
        return msgs

    def _adopt_link_id(self, m) -> None:
        c = self.conn
        if (m.get_link_id() != 0 and c.target_system == m.get_srcSystem()
                and c.target_component == m.get_srcComponent()):  # fmt: skip
            c.mav.signing.link_id = m.get_link_id()


def attach_recorder(conn, tlog: TlogWriter) -> None:
    """Record every message received on ``conn`` and every message sent through it."""

    def on_receive(_conn, msg) -> None:
        if msg.get_type() != "BAD_DATA":
            tlog.write_message(msg)

    conn.message_hooks.append(on_receive)
    conn.mav.set_send_callback(tlog.write_message)


def send_gcs_heartbeat(conn) -> None:
    """Our HEARTBEAT: a companion/GCS-type peer with no autopilot."""
    conn.mav.heartbeat_send(M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def wait_vehicle(conn, cfg: LinkConfig):
    """Introduce ourselves and wait for the vehicle's HEARTBEAT (LinkError on timeout)."""
    deadline = time.monotonic() + cfg.heartbeat_wait_s
    while True:
        send_gcs_heartbeat(conn)
        left = deadline - time.monotonic()
        if left <= 0:
            raise LinkError(
                f"no HEARTBEAT from vehicle system {cfg.vehicle_system} within "
                f"{cfg.heartbeat_wait_s:g} s: is the vehicle running, and is the connection "
                "string right (udp:HOST:PORT dials a listening vehicle, udpin: listens)?"
            )
        try:
            return cmav.wait_heartbeat(conn, timeout_s=min(1.0, left), system_id=cfg.vehicle_system)
        except LinkError:
            continue


def request_rates(conn, rates_hz: dict, *, ack_wait_s: float) -> dict[str, str]:
    """SET_MESSAGE_INTERVAL for each message, one at a time (COMMAND_ACK does not say
    which message it answers); REQUEST_DATA_STREAM for the group of any message whose
    request is not ACCEPTED in time. Returns message -> how it was requested."""
    outcome: dict[str, str] = {}
    for name, hz in rates_hz.items():
        msg_id = getattr(M, f"MAVLINK_MSG_ID_{name}", None)
        if msg_id is None:
            raise LinkError(f"rates_hz: {name!r} is not a MAVLink message name")
        cmav.set_message_interval(conn, msg_id, float(hz))
        deadline = time.monotonic() + ack_wait_s
        while time.monotonic() < deadline:
            ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.05)
            if ack is not None and ack.command == M.MAV_CMD_SET_MESSAGE_INTERVAL:
                ok = ack.result == M.MAV_RESULT_ACCEPTED
                outcome[name] = "interval" if ok else f"refused (MAV_RESULT {ack.result})"
                break
    groups: dict[int, float] = {}
    for name, hz in rates_hz.items():
        if outcome.get(name) == "interval":
            continue
        group = STREAM_GROUP.get(name)
        if group is None:
            log.warning("%s: SET_MESSAGE_INTERVAL not accepted and no known stream group", name)
            outcome[name] = "unconfirmed"
            continue
        groups[group] = max(groups.get(group, 0.0), float(hz))
        outcome[name] = "data-stream"
    for group, hz in groups.items():
        log.info("falling back to REQUEST_DATA_STREAM for stream group %d at %g Hz", group, hz)
        conn.mav.request_data_stream_send(
            conn.target_system, conn.target_component, group, max(1, int(round(hz))), 1
        )
    return outcome


@dataclass
class RateMonitor:
    """Arrival rates per message type, measured in vehicle time (time_boot_ms)."""

    first_ms: dict[str, int] = field(default_factory=dict)
    last_ms: dict[str, int] = field(default_factory=dict)
    count: dict[str, int] = field(default_factory=dict)

    def saw(self, name: str, time_boot_ms: int) -> None:
        if name not in self.first_ms:
            self.first_ms[name] = time_boot_ms
            self.count[name] = 0
        if time_boot_ms != self.last_ms.get(name):  # lockstep re-publishes frame 0
            self.count[name] += 1
        self.last_ms[name] = time_boot_ms

    def rate_hz(self, name: str) -> float:
        if name not in self.first_ms or self.count[name] < 2:
            return 0.0
        span_s = (self.last_ms[name] - self.first_ms[name]) / 1000.0
        return (self.count[name] - 1) / span_s if span_s > 0 else 0.0

    def shortfalls(self, wanted_hz: dict, tolerance: float) -> list[str]:
        """Messages arriving slower than tolerance * wanted, as readable lines."""
        out = []
        for name, hz in wanted_hz.items():
            got = self.rate_hz(name)
            if got < tolerance * hz:
                out.append(f"{name} arrives at {got:.1f} Hz (requested {hz:g} Hz)")
        return out


class OverrideSender:
    """RC_CHANNELS_OVERRIDE: ch1/2/4 from the sticks, ch3 constant, ch5-8 = 65535."""

    def __init__(self, conn, *, throttle_pwm: int | None, on_sent: Callable | None = None):
        self.conn = conn
        self.ch3 = OVERRIDE_IGNORE if throttle_pwm is None else int(throttle_pwm)
        self.sent = 0
        self.released = False
        self._on_sent = on_sent

    def send(self, pwm_1_2_4: tuple[int, int, int]) -> None:
        a, e, r = pwm_1_2_4
        for v in (a, e, r):
            # The last line of defence: sanitised actions can never get here out of range.
            if not (isinstance(v, int) and PWM_MIN_US <= v <= PWM_MAX_US):
                raise AssertionError(f"refusing to send PWM {v!r}")
        i = OVERRIDE_IGNORE
        c = self.conn
        mavcodec.send(c.mav, c.mav.rc_channels_override_encode(
            c.target_system, c.target_component, a, e, self.ch3, r, i, i, i, i
        ))  # fmt: skip
        self.sent += 1

    def release(self) -> None:
        """Channels 1-4 back to the radio / neutral (value 0); 5-8 untouched."""
        z, i = OVERRIDE_RELEASE, OVERRIDE_IGNORE
        c = self.conn
        c.mav.rc_channels_override_send(c.target_system, c.target_component, z, z, z, z, i, i, i, i)
        self.released = True


def request_ekf_origin(conn, *, vehicle_system: int, timeout_s: float = 2.0):
    """GPS_GLOBAL_ORIGIN (the origin of LOCAL_POSITION_NED) via MAV_CMD_REQUEST_MESSAGE,
    as (lat deg, lon deg, alt m MSL), or None if the vehicle does not answer in time."""
    deadline = time.monotonic() + timeout_s
    next_ask = 0.0
    while (left := deadline - time.monotonic()) > 0:
        if time.monotonic() >= next_ask:
            conn.mav.command_long_send(
                vehicle_system, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, 0, 0, 0, 0, 0, 0,
            )  # fmt: skip
            next_ask = time.monotonic() + 0.5
        m = conn.recv_match(type="GPS_GLOBAL_ORIGIN", blocking=True, timeout=min(0.2, left))
        if m is not None and m.get_srcSystem() == vehicle_system:
            return m.latitude / 1e7, m.longitude / 1e7, m.altitude / 1000.0
    return None


def read_params(conn, names: list[str], *, vehicle_system: int, timeout_s: float = 3.0) -> dict:
    """The named parameters (PARAM_REQUEST_READ by name, re-asked every 0.5 s), as far as
    the vehicle answers within ``timeout_s``. The PARAM_VALUE answers land in the tlog."""
    got: dict[str, float] = {}
    deadline = time.monotonic() + timeout_s
    next_ask = 0.0
    while (left := deadline - time.monotonic()) > 0 and len(got) < len(names):
        if time.monotonic() >= next_ask:
            for n in names:
                if n not in got:
                    conn.mav.param_request_read_send(vehicle_system, 1, n.encode(), -1)
            next_ask = time.monotonic() + 0.5
        m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=min(0.2, left))
        if m is not None and m.get_srcSystem() == vehicle_system:
            pid = (
                m.param_id.decode(errors="replace") if isinstance(m.param_id, bytes) else m.param_id
            )
            pid = pid.rstrip("\x00")
            if pid in names:
                got[pid] = float(m.param_value)
    return got


def rc_calibration(params: dict) -> RcCalibration:
    """The vehicle's RCn_MIN/TRIM/MAX/REVERSED for channels 1-4 (from ``read_params``),
    through which sticks map to PWM as ArduPlane applies them to override values. A vehicle
    that reported none keeps the project's 1000/1500/2000 (with a warning); an impossible
    calibration is a LinkError."""
    names = RcCalibration.param_names()
    got = {k: v for k, v in params.items() if k in names}
    if not got:
        log.warning("vehicle did not answer RCn_MIN/TRIM/MAX/REVERSED: sticks map to "
                    "1000-2000 us around 1500, not reversed")  # fmt: skip
    elif len(got) < len(names):
        log.warning("vehicle did not report %s: ArduPilot defaults used for those",
                    ", ".join(n for n in names if n not in got))  # fmt: skip
    try:
        cal = RcCalibration.from_params(got)
    except ValueError as exc:
        raise LinkError(f"the vehicle's RC calibration is unusable: {exc}") from exc
    problems = cal.stick_problems()
    if problems:
        raise LinkError("the vehicle's RC calibration cannot carry the sticks: "
                        + "; ".join(problems))  # fmt: skip
    for n, c in zip(("aileron", "elevator", "throttle", "rudder"), (1, 2, 3, 4), strict=True):
        ch = cal.channel(c)
        log.info("RC%d (%s): min %g, trim %g, max %g us%s", c, n, ch.min_us, ch.trim_us,
                 ch.max_us, ", reversed" if ch.reversed else "")  # fmt: skip
    return cal


def command_mode(conn, vehicle_system: int, mode: int) -> None:
    """MAV_CMD_DO_SET_MODE to ArduPlane mode number ``mode`` (fire and forget)."""
    conn.mav.command_long_send(vehicle_system, 1, M.MAV_CMD_DO_SET_MODE, 0,
                               M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode, 0, 0, 0, 0, 0)  # fmt: skip


def ensure_manual(conn, hb, *, set_manual: bool, vehicle_system: int, timeout_s: float = 3.0):
    """The vehicle must be an ArduPilot plane in MANUAL before the companion commands it.

    In another mode (AUTO, FBWA, ...) ArduPlane flies itself, and stick mixing applies the
    overrides on top. Refuses with a LinkError naming the mode, or with ``set_manual``
    commands MANUAL (MAV_CMD_DO_SET_MODE) and waits for a HEARTBEAT that shows it.
    A vehicle that is not ArduPilot is passed with a warning: its custom_mode means
    something else. Returns the HEARTBEAT in MANUAL (or the one given).
    """
    if hb.autopilot != M.MAV_AUTOPILOT_ARDUPILOTMEGA:
        log.warning("vehicle autopilot %d is not ArduPilot: its flight mode is not checked",
                    hb.autopilot)  # fmt: skip
        return hb
    if hb.custom_mode == MODE_MANUAL:
        return hb
    if not set_manual:
        raise LinkError(
            f"vehicle is in mode {hb.custom_mode} ({mode_name(hb.custom_mode)}), not MANUAL (0): in another mode ArduPlane "
            "flies itself and mixes RC overrides in; switch it to MANUAL, or pass --set-manual"
        )
    log.warning("vehicle in mode %d: commanding MANUAL (--set-manual)", hb.custom_mode)
    deadline = time.monotonic() + timeout_s
    next_ask = 0.0
    while time.monotonic() < deadline:
        if time.monotonic() >= next_ask:
            command_mode(conn, vehicle_system, MODE_MANUAL)
            next_ask = time.monotonic() + 1.0
        m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2)
        if m is not None and m.get_srcSystem() == vehicle_system and m.type != M.MAV_TYPE_GCS:
            if m.custom_mode == MODE_MANUAL:
                log.info("vehicle is in MANUAL")
                return m
    raise LinkError(f"vehicle did not switch to MANUAL within {timeout_s:g} s")
