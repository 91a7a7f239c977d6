"""Benchmark: the companion's per-frame pieces, reference path beside fast path (issue 18).

A real lockstep flight (bridge + companion, expert, task 1, ``--record``) is flown once;
its tlog is then replayed, in this process, through each piece of the companion's
per-frame path twice, interleaved in rounds so that machine load falls on both alike:

- receive: the vehicle's frames as datagrams into a ``udpin`` link, read by pymavlink's
  ``recv_match`` (the reference) and by ``companion.link.MessageReader``;
- state: ``StatePipeline`` with filterpy's KalmanFilter (``kalman="filterpy"``) and with
  the per-axis filter (``"axes"``, the default), the same messages, ATTITUDE +
  LOCAL_POSITION_NED per frame; the lean numpy filter (``"lean"``) is printed beside them;
- recording: ``TlogWriter`` one ``write`` per record and batched (one per frame).

Both paths give the same results (the per-axis filter to rounding, within 1e-9; tests/companion/test_link.py,
tests/flightmath/test_estimation.py, tests/common/test_jsonio_tlog.py). Printed: microseconds
per frame for each, and the ratio; the best of the rounds.

Usage: python bench/bench_companion_frame.py [--seconds 300] [--rounds 5] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(REPO), str(REPO / "tests")]

from bridge_fixture import start_bridge, stop_bridge  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from common.tlog import TlogWriter  # noqa: E402
from common.trackfile import load_track  # noqa: E402
from companion.link import MessageReader  # noqa: E402
from flightmath.pipeline import StatePipeline  # noqa: E402

TRACK = "configs/tracks/task1.yaml"


def fly(seconds: float, tlog: Path) -> None:
    proc, port = start_bridge("--clock", "lockstep", "--mission", TRACK,
                              "--config", "configs/bridge/eval.yaml", "--seed", "21000")  # fmt: skip
    try:
        env = dict(os.environ, PYTHONPATH=str(REPO))
        subprocess.run(
            [sys.executable, "-m", "companion", "--connect", f"udp:127.0.0.1:{port}",
             "--pilot", "expert", "--mission-from-vehicle", "--duration", str(seconds),
             "--record", str(tlog), "--quiet"],
            cwd=REPO, env=env, check=True, capture_output=True,
        )  # fmt: skip
    finally:
        stop_bridge(proc)


def vehicle_messages(tlog: Path) -> list:
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    out = []
    while (m := log.recv_match()) is not None:
        if m.get_srcSystem() == 1:
            out.append(m)
    return out


def time_receive(frames: list[bytes], fast: bool) -> float:
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", dialect="ardupilotmega")
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    addr, reader = conn.port.getsockname(), MessageReader(conn)
    spent = 0.0
    for f in frames:
        tx.sendto(f, addr)
        t0 = time.perf_counter()
        m = reader.recv(0.01) if fast else conn.recv_match(blocking=True, timeout=0.01)
        spent += time.perf_counter() - t0
        assert m is not None
    tx.close()
    conn.close()
    return spent


def time_state(msgs: list, track, kalman: str) -> float:
    pipe = StatePipeline(track, kalman=kalman)
    t0 = time.perf_counter()
    for m in msgs:
        if m.get_type() == "LOCAL_POSITION_NED":
            pipe.on_local_position_ned(m.time_boot_ms, m.x, m.y, m.z, m.vx, m.vy, m.vz)
        elif m.get_type() == "ATTITUDE":
            pipe.on_attitude_ms(m.time_boot_ms, m.roll, m.pitch, m.yaw, m.rollspeed,
                                m.pitchspeed, m.yawspeed)  # fmt: skip
    return time.perf_counter() - t0


def time_record(msgs: list, batched: bool, out: Path) -> float:
    w = TlogWriter(out, overwrite=True, batched=batched)
    t0 = time.perf_counter()
    for m in msgs:
        w.write_message(m)
        if batched and m.get_type() == "ATTITUDE":
            w.flush()
    w.flush()
    spent = time.perf_counter() - t0
    w.close()
    return spent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--seconds", type=float, default=300.0, help="vehicle seconds to fly")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (best is kept)")
    ap.add_argument("--json", metavar="OUT", help="write the figures as JSON")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tlog = Path(tmp) / "flight.tlog"
        fly(args.seconds, tlog)
        msgs = vehicle_messages(tlog)
        frames = [bytes(m.get_msgbuf()) for m in msgs]
        n_frames = sum(m.get_type() == "ATTITUDE" for m in msgs)
        state_msgs = [m for m in msgs if m.get_type() in ("ATTITUDE", "LOCAL_POSITION_NED")]
        track, _ = load_track(TRACK)
        best: dict[str, float] = {}
        pieces = {
            "receive: recv_match": lambda: time_receive(frames, False),
            "receive: MessageReader": lambda: time_receive(frames, True),
            "state: filterpy": lambda: time_state(state_msgs, track, "filterpy"),
            "state: axes filter": lambda: time_state(state_msgs, track, "axes"),
            "record: a write per record": lambda: time_record(msgs, False, Path(tmp) / "a"),
            "record: a write per frame": lambda: time_record(msgs, True, Path(tmp) / "b"),
        }
        extra = {"state: lean filter": lambda: time_state(state_msgs, track, "lean")}
        for _ in range(args.rounds):
            for name, f in {**pieces, **extra}.items():
                best[name] = min(best.get(name, float("inf")), f())
    per_frame_us = {k: v / n_frames * 1e6 for k, v in best.items()}
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"load {os.getloadavg()[0]:.1f}; {n_frames} frames, {len(msgs)} vehicle messages, "
          f"best of {args.rounds}")  # fmt: skip
    names = list(pieces)
    for ref, new in zip(names[::2], names[1::2], strict=True):
        a, b = per_frame_us[ref], per_frame_us[new]
        print(f"  {ref:28s} {a:8.1f} us/frame   {new.split(': ')[1]:22s} {b:8.1f} us/frame"
              f"   ratio {a / b:4.2f}x")  # fmt: skip
    lean, axes = per_frame_us["state: lean filter"], per_frame_us["state: axes filter"]
    print(f"  {'state: lean filter':28s} {lean:8.1f} us/frame   {'axes filter':22s} {axes:8.1f}"
          f" us/frame   ratio {lean / axes:4.2f}x")  # fmt: skip
    total_ref, total_new = (
        sum(per_frame_us[k] for k in names[::2]),
        sum(per_frame_us[k] for k in names[1::2]),
    )
    print(f"  these three pieces: {total_ref:.1f} -> {total_new:.1f} us/frame "
          f"({total_ref / total_new:.2f}x)")  # fmt: skip
    if args.json:
        Path(args.json).write_text(json.dumps({"frames": n_frames, "us_per_frame": per_frame_us}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
