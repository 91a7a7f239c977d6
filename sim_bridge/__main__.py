"""python -m sim_bridge: serve a JSBSim fighter as MAVLink system 1 over UDP.

Example::

    python -m sim_bridge --aircraft f16 --listen 127.0.0.1:14550 --clock lockstep \\
        --mission configs/tracks/task1.yaml

Runs until SIGINT / SIGTERM, then exits 0. See docs/sim_bridge.md.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys

from common.atomic import atomic_write
from common.config import load_config
from common.errors import BcpilotError
from common.mav import load_signing_key
from common.trackfile import load_track

from .aircraft import load_aircraft
from .clock import parse_clock
from .config import BridgeConfig

log = logging.getLogger("sim_bridge")


def _hostport(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not host:
        raise argparse.ArgumentTypeError(f"{text!r}: expected HOST:PORT")
    try:
        p = int(port)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: port {port!r} is not a number") from None
    if not 0 <= p <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r}: port must be 0..65535")
    return host, p


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m sim_bridge",
        description="A JSBSim fighter that behaves like a MAVLink fixed-wing autopilot "
        "(system 1, ArduPlane conventions) over UDP.",
    )
    ap.add_argument(
        "--aircraft",
        help="aircraft name (configs/aircraft/NAME.yaml) or YAML path (default: from config, f16)",
    )
    ap.add_argument(
        "--listen",
        type=_hostport,
        default=("127.0.0.1", 14550),
        metavar="HOST:PORT",
        help="UDP address to bind (default 127.0.0.1:14550; port 0 picks a free port)",
    )
    ap.add_argument(
        "--clock",
        default="realtime",
        metavar="realtime|lockstep|speedup:N",
        help="realtime (default), lockstep (wait for the pilot each frame) or speedup:N",
    )
    ap.add_argument(
        "--mission",
        metavar="TRACK.yaml",
        help="track file preloaded as the stored mission; also the initial position and heading",
    )
    ap.add_argument(
        "--config", metavar="FILE", help="bridge config YAML (see configs/bridge/default.yaml)"
    )
    ap.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of realism noise, turbulence and initial-condition jitter (default 0)",
    )
    ap.add_argument(
        "--out",
        type=_hostport,
        action="append",
        default=[],
        metavar="HOST:PORT",
        help="also push telemetry to this address (repeatable)",
    )
    ap.add_argument(
        "--port-file", metavar="PATH", help="write the bound UDP port here once listening"
    )
    ap.add_argument(
        "--signing-key", metavar="FILE", help="MAVLink 2 signing key (overrides the config)"
    )
    ap.add_argument("--log-level", default="INFO", choices=["DEBUG", "INFO", "WARNING", "ERROR"])
    return ap  # fmt: skip


def _write_port_file(path: str, port: int) -> None:
    with atomic_write(path, "w") as f:
        f.write(f"{port}\n")


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=args.log_level,
        format="%(asctime)s %(name)s %(levelname)s: %(message)s",
        stream=sys.stderr,
    )
    logging.getLogger("pymavlink").setLevel(logging.WARNING)  # its per-stream signing chatter
    try:
        return _run(args)
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1


def build_bridge(args, *, memory_link: bool = False, wall_clock=None):
    """The ``Bridge`` these arguments describe; with ``memory_link`` it has no socket
    (``sim_bridge.loopback``: the in-process driver), else it listens on ``--listen``."""
    import time

    from .server import Bridge  # after logging is configured

    cfg = load_config(BridgeConfig, args.config) if args.config else BridgeConfig()
    clock = parse_clock(args.clock)
    aircraft = load_aircraft(args.aircraft or cfg.aircraft)
    track = origin = None
    if args.mission:
        track, origin = load_track(args.mission)
    key_file = args.signing_key or cfg.signing_key_file
    key = load_signing_key(os.path.expanduser(key_file)) if key_file else None
    factory = None
    if memory_link:
        from .loopback import MemoryLink

        def factory(rejects):
            return MemoryLink(rejects=rejects, signing_key=key, peer_timeout_s=cfg.peer_timeout_s)

    bridge = Bridge(
        cfg, aircraft, clock=clock, listen=args.listen, out=tuple(args.out),
        track=track, track_origin=origin, seed=args.seed, signing_key=key,
        link_factory=factory, wall_clock=wall_clock or time.monotonic,
    )  # fmt: skip
    return bridge, aircraft, track, key


def _run(args) -> int:
    try:
        bridge, aircraft, track, key = build_bridge(args)
    except OSError as exc:
        log.error("cannot listen on %s:%d: %s", args.listen[0], args.listen[1], exc.strerror or exc)
        return 1
    clock = bridge.clock
    host, port = bridge.link.address
    log.info("listening on %s:%d (clock %s)", host, port, clock)
    log.info(
        "aircraft %s, %s%s%s",
        aircraft.name,
        bridge.vehicle.ic.describe(),
        f", mission {track.name} ({track.n_waypoints} waypoints)" if track else "",
        ", signing on" if key else "",
    )
    if args.port_file:
        _write_port_file(args.port_file, port)

    def stop(signum, _frame):
        bridge.stopping = True

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    try:
        bridge.run()
    finally:
        log.info(
            "stopping at t=%.1f s sim, frame %d; rejected: %s",
            bridge.t_s,
            bridge.frame,
            bridge.rejects.summary(),
        )
        bridge.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
