"""Benchmark: the lockstep MAVLink loop vs raw in-process JSBSim (issue 2 "Benchmark").

Both step the same aircraft at the same FDM rate (120 Hz, 0.1 s frames):
  raw       -- sim_bridge.vehicle.Vehicle stepping in this process, no I/O;
  lockstep  -- ``python -m sim_bridge --clock lockstep`` on loopback with a
               client that answers every ATTITUDE with an RC_CHANNELS_OVERRIDE
               (pymavlink on both sides), i.e. the full MAVLink round trip.
Prints simulated seconds per wall second for both and their ratio
(target: lockstep >= 0.7 x raw). Usage: python bench/bench_bridge.py [--sim-s 120]
``--instructions /tmp/base .`` counts instructions per frame of each checkout's bridge in
process under valgrind instead (noise-free on a shared machine; issue 18, lever 3).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(REPO), str(REPO / "tests")]
os.environ["MAVLINK20"] = "1"

from bridge_fixture import start_bridge, stop_bridge  # noqa: E402
from pymavlink.dialects.v20 import ardupilotmega as M  # noqa: E402

from sim_bridge.aircraft import load_aircraft  # noqa: E402
from sim_bridge.vehicle import Vehicle  # noqa: E402


def wings_level(roll_rad: float, pitch_rad: float) -> tuple[float, float]:
    """A trivial pilot so long runs never spiral into the ground (same on both sides)."""
    return max(-0.3, min(0.3, -1.0 * roll_rad)), max(-0.3, min(0.3, -0.5 * pitch_rad))


def raw_rate(aircraft: str, sim_s: float, period_s: float = 0.1) -> float:
    v = Vehicle(load_aircraft(aircraft))
    n = int(round(sim_s / period_s))
    steps = v.steps_for(period_s)
    get = v._get
    roll, pitch = get["attitude/phi-rad"], get["attitude/theta-rad"]
    t0 = time.perf_counter()
    for _ in range(n):
        a, e = wings_level(roll(), pitch())
        v.step_raw((a, e, 0.0), steps)
    wall = time.perf_counter() - t0
    if v.crashed:
        raise RuntimeError(f"raw run crashed: {v.crashed}")
    return n * period_s / wall


def lockstep_rate(
    aircraft: str, sim_s: float, period_s: float = 0.1, extra: tuple[str, ...] = ()
) -> tuple[float, dict]:
    proc, port = start_bridge(
        "--clock", "lockstep", "--aircraft", aircraft, "--log-level", "WARNING", *extra
    )
    try:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.connect(("127.0.0.1", port))
        sock.settimeout(5.0)
        mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
        sock.send(mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(mav))
        n = int(round(sim_s / period_s))
        answered, last_ms, t0 = 0, -1, None
        msgs = 0
        while answered < n:
            data = sock.recv(65535)
            for m in mav.parse_buffer(data) or ():
                msgs += 1
                if m.get_msgId() == M.MAVLINK_MSG_ID_ATTITUDE and m.time_boot_ms != last_ms:
                    last_ms = m.time_boot_ms
                    a, e = wings_level(m.roll, m.pitch)
                    ov = mav.rc_channels_override_encode(
                        1, 1, int(1500 + 500 * a), int(1500 + 500 * e), 65535, 1500,
                        65535, 65535, 65535, 65535,
                    )  # fmt: skip
                    sock.send(ov.pack(mav))
                    if t0 is None:
                        t0 = time.perf_counter()  # the clock starts at the first answered frame
                    answered += 1
        wall = time.perf_counter() - t0
        sim = last_ms / 1000.0
        return sim / wall, {"frames": answered, "messages": msgs, "sim_s": sim, "wall_s": wall}
    finally:
        stop_bridge(proc)


def breakdown_us(aircraft: str, n: int = 2000) -> dict[str, float]:
    """Per-frame costs of the pieces, in process: where the lockstep frame time goes."""
    from sim_bridge import telemetry as tm
    from sim_bridge.counters import Rejects
    from sim_bridge.inputs import StickInputs

    v = Vehicle(load_aircraft(aircraft))
    tx = M.MAVLink(None, srcSystem=1, srcComponent=1)
    gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
    inputs = StickInputs(rejects=Rejects())
    out: dict[str, float] = {}

    def timed(name, fn):
        t0 = time.perf_counter()
        for _ in range(n):
            r = fn()
        out[name] = (time.perf_counter() - t0) / n * 1e6
        return r

    timed("fdm_12_steps", lambda: v.step_raw((0.0, 0.0, 0.0), 12))
    s = timed("state_snapshot", v.state)

    def frame_bytes():
        ms = 100
        return b"".join(
            m.pack(tx)
            for m in (
                tm.global_position_int(s, ms),
                tm.local_position_ned(s, ms),
                tm.rc_channels(inputs.channel_pwm(1350), ms),
                tm.attitude(s, ms),
            )
        )

    data = timed("build_and_pack_frame_4_msgs", frame_bytes)
    rx = M.MAVLink(None)
    timed("client_parse_frame_4_msgs", lambda: rx.parse_buffer(data))
    ov = gcs.rc_channels_override_encode(1, 1, 1500, 1500, 65535, 1500, 65535, 65535, 65535, 65535)
    ovb = timed("client_pack_override", lambda: ov.pack(gcs))
    brx = M.MAVLink(None)
    brx.robust_parsing = True
    msg = timed("bridge_parse_override", lambda: brx.parse_buffer(ovb)[0])
    timed("bridge_apply_override", lambda: inputs.on_rc_override(msg, 0.0))
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    timed("send_recv_one_datagram_same_process", lambda: (a.send(data), b.recv(2048)))
    return out


_ECHO = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
print(s.getsockname()[1], flush=True)
while True:
    d, a = s.recvfrom(4096)
    if d == b"quit":
        break
    s.sendto(d, a)
"""


def udp_round_trip_us(n: int = 5000) -> float:
    """Median loopback UDP ping-pong between two Python processes: the floor of any
    lockstep frame (the bridge and its pilot wake each other twice per frame)."""
    import statistics
    import subprocess

    echo = subprocess.Popen([sys.executable, "-c", _ECHO], stdout=subprocess.PIPE, text=True)
    try:
        port = int(echo.stdout.readline())
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.settimeout(5.0)
        payload = bytes(280)  # about one telemetry frame
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            s.sendto(payload, ("127.0.0.1", port))
            s.recvfrom(4096)
            times.append(time.perf_counter() - t0)
        s.sendto(b"quit", ("127.0.0.1", port))
        return statistics.median(times) * 1e6
    finally:
        echo.wait(5)


_FRAMES = """
import os, socket, sys
root, n, raw = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "raw"
sys.path.insert(0, root)
os.chdir(root)
from pymavlink.dialects.v20 import ardupilotmega as M
from common.config import load_config
from common.trackfile import load_track
from sim_bridge.aircraft import load_aircraft
from sim_bridge.clock import parse_clock
from sim_bridge.config import BridgeConfig
from sim_bridge.server import Bridge
track, origin = load_track("configs/tracks/task1.yaml")
b = Bridge(load_config(BridgeConfig, "configs/bridge/eval.yaml"), load_aircraft("f16"),
           clock=parse_clock("lockstep"), listen=("127.0.0.1", 0), track=track,
           track_origin=origin, seed=1)
gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
ov = gcs.rc_channels_override_encode(1, 1, 1500, 1520, 65535, 1500, 65535, 65535, 65535,
                                     65535).pack(gcs)
tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
tx.bind(("127.0.0.1", 0))
for _ in range(n):
    if raw:
        b.vehicle.step_raw((0.0, 0.04, 0.0), b.steps_per_frame)
        continue
    tx.sendto(ov, b.link.address)
    for m, peer in b.link.receive():
        b.handle(m, peer)
    b.advance()
    tx.recv(65535)
"""


def instructions_per_frame(root: Path, raw: bool, n: tuple[int, int] = (20, 220)) -> float:
    """Instructions (valgrind callgrind's Ir) per lockstep frame of checkout ``root``'s
    bridge in process: override in, receive, handle, step, publish, datagram out; or, with
    ``raw``, ``Vehicle.step_raw`` alone. Two lengths, so start-up cancels out. Noise-free,
    unlike any timing on a shared VM; about a minute of valgrind per length."""
    import re
    import subprocess

    counts = []
    for frames in n:
        out = subprocess.run(
            ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable,
             "-c", _FRAMES, str(root), str(frames), "raw" if raw else "frame"],
            capture_output=True, text=True, check=True, env=dict(os.environ, PYTHONHASHSEED="0"),
        ).stderr  # fmt: skip
        counts.append(int(re.search(r"Collected : (\d+)", out).group(1)))
    return (counts[1] - counts[0]) / (n[1] - n[0])


def instructions(roots: list[Path]) -> int:
    phys = instructions_per_frame(roots[-1], raw=True)
    print(f"Vehicle.step_raw (JSBSim, 12 steps): {phys / 1e3:8.0f} k instructions per frame")
    for r in roots:
        total = instructions_per_frame(r, raw=False)
        print(
            f"{r}: frame {total / 1e3:8.0f} k, of which not physics {(total - phys) / 1e3:8.0f} k"
        )
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-s", type=float, default=300.0, help="simulated seconds per measurement")
    ap.add_argument("--aircraft", default="f16")
    ap.add_argument("--repeat", type=int, default=3, help="alternate raw/lockstep this many times")
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument(
        "--instructions", type=Path, nargs="+", metavar="ROOT",
        help="only count instructions per frame (valgrind) of each checkout's bridge in "
        "process, e.g. a git worktree of the baseline and this one",
    )  # fmt: skip
    args = ap.parse_args()
    if args.instructions:
        return instructions([r.resolve() for r in args.instructions])
    raws, locks = [], []
    for _ in range(args.repeat):
        raws.append(raw_rate(args.aircraft, args.sim_s))
        r, info = lockstep_rate(args.aircraft, args.sim_s)
        locks.append(r)
    raw, lock = max(raws), max(locks)
    parts = breakdown_us(args.aircraft)
    parts["udp_round_trip_two_processes_median"] = udp_round_trip_us()
    out = {
        "aircraft": args.aircraft,
        "fdm_rate_hz": 120,
        "frame_s": 0.1,
        "raw_sim_s_per_wall_s": raw,
        "lockstep_sim_s_per_wall_s": lock,
        "ratio": lock / raw,
        "target_ratio": 0.7,
        "lockstep_frame_wall_us": 0.1 / lock * 1e6,
        "raw_frame_wall_us": 0.1 / raw * 1e6,
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}",
        "runs": {"raw": raws, "lockstep": locks},
        "breakdown_us": parts,
    }
    print(
        f"raw JSBSim ({args.aircraft}, 120 Hz):  {raw:8.1f} sim s / wall s  ({out['raw_frame_wall_us']:.0f} us per 0.1 s frame)"
    )
    print(
        f"lockstep MAVLink loop:        {lock:8.1f} sim s / wall s  ({out['lockstep_frame_wall_us']:.0f} us per frame)"
    )
    print(f"ratio lockstep / raw:         {lock / raw:8.2f}   (target >= 0.70)")
    print("per-frame pieces, in process (us):")
    for k, val in parts.items():
        print(f"  {k:38s} {val:7.1f}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
