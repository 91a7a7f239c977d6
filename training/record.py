"""``python -m training record --connect STR --out FILE.tlog [--duration S]``

A passive recorder for any MAVLink stream: our bridge (``udpout:127.0.0.1:PORT``),
a real vehicle or a ground station's forwarded link (``udpin:0.0.0.0:14550``),
a serial port. It announces itself as a ground-station logger (HEARTBEAT from
system 255, component MAV_COMP_ID_LOG = 155) so a UDP vehicle streams to it,
downloads the vehicle's mission at start so the log carries its waypoints, and
then writes every message it receives -- and the few it sends -- to a standard
tlog (MAVProxy's format) as it goes.

Crash-safe: each record reaches the OS in one unbuffered write as its message
arrives (``common.tlog.TlogWriter``; the receive loop wakes every 0.1 s), so
after ``kill -9`` the log is readable up to its last message. SIGINT/SIGTERM
or ``--duration`` stop it cleanly (flush, close, exit 0). It never overwrites
a log unless ``--overwrite`` is given. It sends no commands.
"""

from __future__ import annotations

import argparse
import collections
import logging
import signal
import socket
import time

from common.errors import BcpilotError, LinkError
from common.jsonio import write_json_atomic
from common.mav import connect, download_mission, load_signing_key, mav, wait_heartbeat
from common.tlog import TlogWriter

log = logging.getLogger("training.record")
HEARTBEAT_PERIOD_S = 1.0
RECV_TIMEOUT_S = 0.1


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--connect", required=True,
                   help="pymavlink connection string, e.g. udpout:127.0.0.1:14550, "
                        "udpin:0.0.0.0:14550, tcp:HOST:PORT, /dev/ttyUSB0")  # fmt: skip
    p.add_argument("--out", required=True, help="tlog file to write")
    p.add_argument("--duration", type=float, help="stop after this many seconds (wall clock)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing log")
    p.add_argument("--no-mission", action="store_true", help="do not download the mission")
    p.add_argument("--source-system", type=int, default=255, help="our system id (default 255)")
    p.add_argument("--source-component", type=int, default=mav.MAV_COMP_ID_LOG,
                   help="our component id (default 155, MAV_COMP_ID_LOG)")  # fmt: skip
    p.add_argument("--vehicle-system", type=int, default=1, help="vehicle system id (default 1)")
    p.add_argument("--wait-s", type=float, default=30.0,
                   help="how long to wait for the vehicle's heartbeat (default 30)")  # fmt: skip
    p.add_argument("--mission-timeout-s", type=float, default=10.0,
                   help="give up the mission download after this long (default 10)")  # fmt: skip
    p.add_argument("--signing-key", help="MAVLink 2 signing key file (32 bytes or 64 hex chars)")
    p.add_argument("--summary", help="write a JSON summary here when done")


class Recorder:
    """Write everything a connection receives (and sends) to a tlog."""

    def __init__(self, conn, writer: TlogWriter) -> None:
        self.conn = conn
        self.writer = writer
        self.received: collections.Counter = collections.Counter()
        self.sent = 0
        self.bad = 0
        self.last_rx_s = time.monotonic()
        conn.message_hooks.append(self._on_receive)
        conn.mav.set_send_callback(self._on_send)

    def _on_receive(self, _conn, msg) -> None:
        mtype = msg.get_type()
        if mtype == "BAD_DATA":
            self.bad += 1
            return
        self.writer.write_message(msg)
        self.received[mtype] += 1
        self.last_rx_s = time.monotonic()

    def _on_send(self, msg) -> None:
        self.writer.write_message(msg)
        self.sent += 1

    def heartbeat(self) -> None:
        self.conn.mav.heartbeat_send(
            mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, mav.MAV_STATE_ACTIVE
        )


def run(args: argparse.Namespace) -> int:
    stop = {"signal": None}

    def on_signal(signum, _frame) -> None:
        stop["signal"] = signal.Signals(signum).name

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return _record(args, stop)
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _record(args: argparse.Namespace, stop: dict) -> int:
    try:
        key = load_signing_key(args.signing_key) if args.signing_key else None
        writer = TlogWriter(args.out, overwrite=args.overwrite)
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    t_start = time.monotonic()
    summary: dict = {"out": str(args.out), "connect": args.connect, "mission_items": None}
    try:
        conn = connect(args.connect, source_system=args.source_system,
                       source_component=args.source_component, signing_key=key)  # fmt: skip
    except LinkError as exc:
        writer.close()
        log.error("%s", exc)
        return 1
    _enlarge_receive_buffer(conn)
    rec = Recorder(conn, writer)
    try:
        hb = _wait_vehicle(rec, args, stop)
        if hb is not None and not args.no_mission and stop["signal"] is None:
            try:
                items = download_mission(conn, timeout_s=args.mission_timeout_s)
                summary["mission_items"] = len(items)
                log.info("mission: %d items downloaded into the log", len(items))
            except LinkError as exc:
                log.warning("mission download failed (%s); recording without it", exc)
        next_hb = time.monotonic()
        warned = False
        while stop["signal"] is None:
            now = time.monotonic()
            if args.duration is not None and now - t_start >= args.duration:
                break
            if now >= next_hb:
                rec.heartbeat()
                next_hb = now + HEARTBEAT_PERIOD_S
            conn.recv_match(blocking=True, timeout=RECV_TIMEOUT_S)  # the hook writes it
            silent = time.monotonic() - rec.last_rx_s
            if silent > 5.0 and not warned:
                log.warning("nothing received for %.0f s; still listening", silent)
            warned = silent > 5.0
    finally:
        writer.close()
        conn.close()
    summary.update(
        stopped_by=stop["signal"] or ("duration" if args.duration is not None else "link"),
        duration_s=time.monotonic() - t_start,
        records=writer.records,
        received=sum(rec.received.values()),
        sent=rec.sent,
        bad_frames=rec.bad,
        by_type=dict(rec.received),
    )
    log.info("%s: %d records (%d received, %d sent, %d bad frames skipped) in %.1f s",
             args.out, writer.records, summary["received"], rec.sent, rec.bad,
             summary["duration_s"])  # fmt: skip
    if args.summary:
        write_json_atomic(args.summary, summary)
    return 0


def _enlarge_receive_buffer(conn, size_bytes: int = 4 << 20) -> None:
    """A lockstep bridge streams thousands of messages per second: give the UDP socket
    room for a few seconds of them, so a briefly starved recorder loses nothing."""
    sock = getattr(conn, "port", None)
    if isinstance(sock, socket.socket) and sock.type == socket.SOCK_DGRAM:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size_bytes)
        got = sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        log.debug("UDP receive buffer %d bytes (asked %d)", got, size_bytes)


def _wait_vehicle(rec: Recorder, args: argparse.Namespace, stop: dict):
    """The vehicle's first heartbeat (announcing ourselves meanwhile), or None."""
    wait_s = args.wait_s if args.duration is None else min(args.wait_s, args.duration)
    deadline = time.monotonic() + wait_s
    while stop["signal"] is None and time.monotonic() < deadline:
        rec.heartbeat()
        try:
            hb = wait_heartbeat(rec.conn, timeout_s=HEARTBEAT_PERIOD_S,
                                system_id=args.vehicle_system)  # fmt: skip
        except LinkError:
            continue
        log.info("vehicle %d (component %d) found", args.vehicle_system, hb.get_srcComponent())
        return hb
    if stop["signal"] is None:
        log.warning("no heartbeat from vehicle %d in %.0f s; recording whatever arrives",
                    args.vehicle_system, wait_s)  # fmt: skip
    return None
