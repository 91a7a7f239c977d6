"""The bridge without a socket: its link as two in-memory datagram queues.

``MemoryLink`` is ``Link`` (same per-peer parsing, packing, batching, rejects) with
the UDP socket replaced by two queues of datagrams: ``inbox`` (peer -> bridge) and
``outbox`` (bridge -> peer). With it, a ``Bridge`` runs its own frame code
(``receive`` -> ``service``) driven by another loop than ``Bridge.run``'s
``select``: the in-process flight driver (``companion.loopback``) calls the two
whenever the companion waits for telemetry. The bytes are pymavlink's, exactly as
they would cross 127.0.0.1.
"""

from __future__ import annotations

import collections

from .counters import Rejects
from .link import Link

#: The one peer of a memory link (an address, as a UDP peer has).
PEER_ADDRESS = ("in-process", 0)


class MemoryLink(Link):
    """A ``Link`` whose datagrams go through ``inbox`` and ``outbox`` (module docstring)."""

    def __init__(
        self,
        *,
        rejects: Rejects,
        signing_key: bytes | None = None,
        peer_timeout_s: float = 30.0,
    ) -> None:
        self.sock = None
        self.address = PEER_ADDRESS
        self.inbox: collections.deque[bytes] = collections.deque()
        self.outbox: collections.deque[bytes] = collections.deque()
        self._init_link(rejects, signing_key, (), peer_timeout_s, 1)

    def fileno(self) -> int:
        raise OSError("a memory link has no file descriptor: drive it in-process")

    def _datagrams(self):
        inbox = self.inbox
        while inbox:
            yield inbox.popleft(), PEER_ADDRESS

    def _sendall(self, data: bytes) -> None:
        if self._targets:  # as on UDP: nothing goes out before the peer has spoken
            self.outbox.append(data)

    def _send_one(self, data: bytes, addr) -> None:
        self.outbox.append(data)

    def close(self) -> None:
        self.inbox.clear()
        self.outbox.clear()
