"""The companion's link to a bridge in the same process: the in-process driver.

A real flight is two processes and two UDP sockets on 127.0.0.1. In-process, the
companion's connection is a pymavlink ``mavudp`` whose transport is the bridge's
``MemoryLink`` (``sim_bridge.loopback``): ``write`` puts a datagram in the bridge's
inbox; ``recv`` takes one from its outbox and, when there is none, runs one
iteration of the bridge's own loop (``Bridge.receive`` then ``Bridge.service``).
Everything else is unchanged on both sides: the companion's start-up and control
loop (``companion.cli.fly``, ``Companion``), the bridge's frame code, and pymavlink
packing and parsing every byte, so the tlog is the same stream of messages.

Only the clock differs. Time that the two processes would spend waiting for each
other does not exist here, so both sides share a ``VirtualClock``: it stands still
while the flight answers frame by frame, and jumps forward when the companion waits
(``select``) by exactly as long as the bridge needs to act on its own (a lockstep
hold's re-publish, a wall heartbeat). A flight then depends on its seeds alone,
never on how busy the machine is.
"""

from __future__ import annotations

import os
import time

from pymavlink import mavutil

from common import mav as cmav

from .config import LinkConfig

#: The smallest step of the virtual clock when the bridge has nothing due sooner, s.
_MIN_STEP_S = 1e-3


class WallClockTimeout(Exception):
    """The in-process flight ran past its wall-clock limit (as ``rollout``'s MAVLink path
    stops a companion that runs too long): a vehicle that never advances (overrides it
    refuses, say) would otherwise keep the companion waiting for ever."""


class VirtualClock:
    """Monotonic seconds that move only when ``advance`` is called."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s

    def advance(self, dt_s: float) -> None:
        self.now_s += dt_s


class LoopbackConnection(mavutil.mavudp):
    """A pymavlink connection to ``bridge`` (a ``Bridge`` built with a ``MemoryLink``)."""

    def __init__(
        self,
        bridge,
        clock: VirtualClock,
        *,
        source_system: int,
        source_component: int,
        wall_timeout_s: float | None = None,
    ):
        # mavudp's own __init__ opens a socket; this one has the bridge's queues instead
        self.port = None
        self.udp_server = False
        self.broadcast = False
        self.last_address = None
        self.timeout = 0
        self.clients = set()
        self.clients_last_alive = {}
        self.resolved_destination_addr = None
        mavutil.mavfile.__init__(self, None, "in-process", source_system=source_system,
                                 source_component=source_component, input=False)  # fmt: skip
        self.bridge = bridge
        self.clock = clock
        self._inbox = bridge.link.inbox
        self._outbox = bridge.link.outbox
        self._deadline = None if wall_timeout_s is None else time.monotonic() + wall_timeout_s
        self.wall_timeout_s = wall_timeout_s
        bridge.start_serving(clock())

    def _pump(self) -> None:
        """One iteration of the bridge's loop: what we sent, then the frame code."""
        bridge = self.bridge
        if self._inbox:
            bridge.receive()
        bridge.service(self.clock())

    def recv(self, n=None):
        out = self._outbox
        if not out:
            self._pump()
        return out.popleft() if out else ""

    def write(self, buf) -> None:
        self._inbox.append(bytes(buf))

    def select(self, timeout) -> bool:
        """Wait for data: virtual time moves on to when the bridge next acts, at most
        ``timeout``."""
        if not self._outbox:
            self._pump()
        if self._outbox:
            return True
        if self._deadline is not None and time.monotonic() > self._deadline:
            raise WallClockTimeout(f"no flight end within {self.wall_timeout_s:g} s of wall time")
        wait = min(float(timeout), self.bridge.wait_s(self.clock()))
        self.clock.advance(max(wait, _MIN_STEP_S))
        self._pump()
        return bool(self._outbox)

    def close(self) -> None:
        pass


def open_loopback(
    bridge, clock: VirtualClock, cfg: LinkConfig, *, wall_timeout_s: float | None = None
) -> LoopbackConnection:
    """``companion.link.open_link`` for a bridge in this process (same ids and signing)."""
    conn = LoopbackConnection(bridge, clock, source_system=cfg.source_system,
                              source_component=cfg.source_component,
                              wall_timeout_s=wall_timeout_s)  # fmt: skip
    if cfg.signing_key_file:
        key = cmav.load_signing_key(os.path.expanduser(cfg.signing_key_file))
        conn.setup_signing(key, sign_outgoing=True, link_id=0)
    conn.target_system = cfg.vehicle_system
    conn.target_component = cmav.VEHICLE_COMPID
    return conn
