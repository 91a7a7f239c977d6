"""UDP link: one socket, many peers, pymavlink's codec for every byte (MAVLINK.md).

Each peer address gets its own ``MAVLink`` parser (so interleaved datagrams
from two clients never corrupt each other's frames); outgoing messages are
packed once by one sender object (system 1, component 1) and sent to every
peer that has sent us a valid message, plus fixed ``--out`` addresses.
Bad datagrams never raise: pymavlink's robust parsing turns them into
BAD_DATA, which is counted by reason.
"""

from __future__ import annotations

import logging
import socket
import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from common import mavcodec

from .counters import Rejects

log = logging.getLogger("sim_bridge.link")

#: Unsigned messages still accepted when signing is on: they carry no authority
#: (a peer announcing itself gets telemetry, as over an unsigned radio).
UNSIGNED_OK = frozenset({mavlink2.MAVLINK_MSG_ID_HEARTBEAT, mavlink2.MAVLINK_MSG_ID_RADIO_STATUS})
#: MAVLink 2 signing timestamps count 10 us units since 2015-01-01.
_SIGNING_EPOCH_S = 1420070400
_MAX_DATAGRAM = 1400


def signing_timestamp() -> int:
    return int((time.time() - _SIGNING_EPOCH_S) * 100_000)


@dataclass
class Peer:
    addr: tuple[str, int]
    parser: mavlink2.MAVLink
    last_rx_wall_s: float
    fixed: bool = False
    sysids: set[int] = field(default_factory=set)


class Link:
    """Non-blocking UDP server socket with per-peer parsing and broadcast sending."""

    def __init__(
        self,
        host: str,
        port: int,
        *,
        rejects: Rejects,
        signing_key: bytes | None = None,
        out: tuple[tuple[str, int], ...] = (),
        peer_timeout_s: float = 30.0,
        max_peers: int = 32,
    ) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind((host, port))
        self.sock.setblocking(False)
        self.address = self.sock.getsockname()
        self._init_link(rejects, signing_key, out, peer_timeout_s, max_peers)

    def _init_link(self, rejects, signing_key, out, peer_timeout_s, max_peers) -> None:
        """Everything but the socket: peers, parsers, the packing sender."""
        self.rejects = rejects
        self.signing_key = signing_key
        self.peer_timeout_s = peer_timeout_s
        self.max_peers = max_peers
        # every message is packed as pymavlink's ``msg.pack(sender)`` packs it (header with
        # the link's sequence number, CRC, signature when signing is on; ``common.mavcodec``,
        # held byte for byte to pymavlink); this class numbers them as ``MAVLink.send``
        # would and puts the bytes on the socket itself.
        self.sender = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        if signing_key is not None:
            s = self.sender.signing
            s.secret_key, s.sign_outgoing, s.link_id = signing_key, True, 0
            s.timestamp = signing_timestamp()
        self.peers: dict[tuple[str, int], Peer] = {}
        self._targets: list[tuple[str, int]] = []
        for addr in out:
            self.peers[addr] = Peer(addr, self._new_parser(), time.monotonic(), fixed=True)
        self._refresh_targets()
        self.rx_datagrams = 0
        self.tx_messages = 0
        self._batch: list[bytes] | None = None

    # -- receiving ------------------------------------------------------------
    def fileno(self) -> int:
        return self.sock.fileno()

    def receive(self) -> list[tuple[object, Peer]]:
        """Everything waiting on the socket, decoded: [(message, peer)], bad data counted."""
        out: list[tuple[object, Peer]] = []
        now = time.monotonic()
        for data, addr in self._datagrams():
            self.rx_datagrams += 1
            peer = self.peers.get(addr)
            new = peer is None
            if new:
                peer = Peer(addr, self._new_parser(), now)
            try:
                msgs = mavcodec.parse_buffer(peer.parser, data) or []
            except Exception as exc:  # robust parsing should not raise; never crash
                self.rejects.add("bad_data")
                log.debug("parse error from %s: %s", addr, exc)
                msgs = []
            good = False
            for m in msgs:
                if self._count_bad(m):
                    continue
                good = True
                out.append((m, peer))
            if good:
                peer.last_rx_wall_s = now
                if new:
                    self._add_peer(peer)
        return out

    def _datagrams(self):
        """(bytes, address) for each datagram waiting on the socket."""
        while True:
            try:
                yield self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:  # e.g. ICMP errors surfaced on the socket
                log.debug("recvfrom: %s", exc)
                return

    def _count_bad(self, m) -> bool:
        mtype = m.get_type()
        if mtype == "BAD_DATA":
            reason = str(getattr(m, "reason", ""))
            if "signature" in reason:
                self.rejects.add("bad_signature")
            elif "CRC" in reason:
                self.rejects.add("bad_crc")
            elif "prefix" in reason:
                self.rejects.add("bad_prefix")
            elif "length" in reason:
                self.rejects.add("bad_length")
            else:
                self.rejects.add("bad_data")
            return True
        if mtype.startswith("UNKNOWN_"):
            self.rejects.add("unknown_message")
            return True
        return False

    def _new_parser(self) -> mavlink2.MAVLink:
        p = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        p.robust_parsing = True
        if self.signing_key is not None:
            p.signing.secret_key = self.signing_key
            p.signing.timestamp = signing_timestamp()
            p.signing.allow_unsigned_callback = lambda _mav, msg_id: msg_id in UNSIGNED_OK
        return p

    def _add_peer(self, peer: Peer) -> None:
        if len(self.peers) >= self.max_peers:
            victims = [p for p in self.peers.values() if not p.fixed]
            if victims:
                oldest = min(victims, key=lambda p: p.last_rx_wall_s)
                del self.peers[oldest.addr]
        self.peers[peer.addr] = peer
        log.info("new peer %s:%d", *peer.addr)
        self._refresh_targets()

    def expire_peers(self) -> None:
        now = time.monotonic()
        gone = [
            a
            for a, p in self.peers.items()
            if not p.fixed and now - p.last_rx_wall_s > self.peer_timeout_s
        ]
        for a in gone:
            log.info("peer %s:%d silent for %.0f s, dropped", a[0], a[1], self.peer_timeout_s)
            del self.peers[a]
        if gone:
            self._refresh_targets()

    def _refresh_targets(self) -> None:
        self._targets = list(self.peers)

    # -- sending --------------------------------------------------------------
    def send(self, msg) -> None:
        """Pack once (sequence number, signature) and send to every peer.

        Between ``begin_batch`` and ``flush`` the packed frames are collected and
        go out as one datagram per peer (as ArduPilot's UDP link sends whatever
        its buffer holds): one syscall per frame instead of one per message.
        """
        buf = self._pack(msg)
        if self._batch is not None:
            self._batch.append(buf)
            return
        self._sendall(buf)

    def _pack(self, msg) -> bytes:
        """One message as bytes, as pymavlink packs it (sequence number, signature): what
        ``MAVLink.send`` writes, without its file write and statistics."""
        sender = self.sender
        buf = mavcodec.frame(msg, sender)
        sender.seq = (sender.seq + 1) % 256
        self.tx_messages += 1
        return buf

    def begin_batch(self) -> None:
        self._batch = []

    def flush(self) -> None:
        batch, self._batch = self._batch, None
        if not batch:
            return
        chunk: list[bytes] = []
        size = 0
        for buf in batch:  # keep datagrams under a typical MTU
            if size + len(buf) > _MAX_DATAGRAM and chunk:
                self._sendall(b"".join(chunk))
                chunk, size = [], 0
            chunk.append(buf)
            size += len(buf)
        self._sendall(b"".join(chunk))

    def _sendall(self, data: bytes) -> None:
        sendto = self.sock.sendto
        for addr in self._targets:
            try:
                sendto(data, addr)
            except OSError as exc:  # full buffer or unreachable peer: drop, keep going
                log.debug("sendto %s: %s", addr, exc)

    def send_to(self, msg, peer: Peer) -> None:
        """Answer one peer only (mission and parameter replies). The link's sequence
        number advances, so other peers see a gap there, as on an ArduPilot channel with
        several ground stations."""
        self._send_one(self._pack(msg), peer.addr)

    def _send_one(self, data: bytes, addr) -> None:
        try:
            self.sock.sendto(data, addr)
        except OSError as exc:
            log.debug("sendto %s: %s", addr, exc)

    def close(self) -> None:
        self.sock.close()
