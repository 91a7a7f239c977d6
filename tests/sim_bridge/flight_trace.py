"""One short lockstep flight (bridge + companion processes, the expert) and its per-frame trace.

The trace is what the companion received and sent, read back from its tlog with
pymavlink: for every frame (one ATTITUDE time_boot_ms) the fields of each telemetry
message of that frame, and of the RC_CHANNELS_OVERRIDE that answered it. Messages whose
content depends on wall time (HEARTBEAT, SYSTEM_TIME) and sequence numbers (wall-clock
heartbeats shift them) are left out. Used by ``test_frame_equality.py`` to hold a pure
speed change to the flight it replaces, and by ``python tests/sim_bridge/flight_trace.py``
to record the reference (``tests/sim_bridge/data/``) with the code of the day.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent.parent
DATA = Path(__file__).resolve().parent / "data"
TRACK = "configs/tracks/task1.yaml"
#: (name, bridge config, seed): the evaluation bridge, the demonstration bridge (wide
#: starts, surface pulses) and the realism example (noise, GPS latency, wind, turbulence).
CASES = (
    ("eval", "configs/bridge/eval.yaml", 11),
    ("demonstrations", "configs/bridge/bcpilot_demonstrations.yaml", 12),
    ("realism", "configs/bridge/realism.yaml", 13),
)
DURATION_S = 25.0
#: vehicle messages of a frame (all but the wall-clock ones) and the pilot's answer
TELEMETRY = (
    "SYS_STATUS",
    "SERVO_OUTPUT_RAW",
    "VFR_HUD",
    "GLOBAL_POSITION_INT",
    "LOCAL_POSITION_NED",
    "RC_CHANNELS",
    "ATTITUDE",
)
COMMAND = "RC_CHANNELS_OVERRIDE"


def fly(config: str, seed: int, tlog: Path, *, root: Path = REPO, duration_s: float = DURATION_S):
    """Fly the expert for ``duration_s`` of vehicle time against a lockstep bridge run
    from ``root`` (a checkout); the companion records ``tlog``."""
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONUNBUFFERED="1")
    port_file = tlog.with_suffix(".port")
    port_file.unlink(missing_ok=True)
    bridge = subprocess.Popen(
        [sys.executable, "-m", "sim_bridge", "--clock", "lockstep", "--config", config,
         "--mission", TRACK, "--seed", str(seed), "--listen", "127.0.0.1:0",
         "--port-file", str(port_file), "--log-level", "WARNING"],
        cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not (port_file.exists() and port_file.read_text().strip()):
            if bridge.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"bridge did not start: {bridge.stderr.read().decode()}")
            time.sleep(0.02)
        port = int(port_file.read_text())
        comp = subprocess.run(
            [sys.executable, "-m", "companion", "--connect", f"udpout:127.0.0.1:{port}",
             "--pilot", "expert", "--mission-from-vehicle", "--seed", str(seed),
             "--duration", repr(duration_s), "--record", str(tlog), "--quiet"],
            cwd=root, env=env, capture_output=True, timeout=300,
        )  # fmt: skip
        if comp.returncode != 0:
            raise RuntimeError(f"companion exited {comp.returncode}: {comp.stderr.decode()}")
    finally:
        bridge.terminate()
        try:
            bridge.wait(10)
        except subprocess.TimeoutExpired:
            bridge.kill()
            bridge.wait()
        port_file.unlink(missing_ok=True)


def trace(tlog: Path) -> dict[str, np.ndarray]:
    """Per frame, each message's fields as float64 (NaN where a stream had no message in
    that frame): {"TYPE": (frames, fields), "TYPE.fields": names}."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    frames: list[dict] = []
    pending: dict = {}
    seen_ms: set[int] = set()
    answered = True
    while (m := conn.recv_msg()) is not None:
        t = m.get_type()
        if t == COMMAND:
            if frames and not answered:
                frames[-1][COMMAND] = m
                answered = True
            continue
        if m.get_srcSystem() != 1 or t not in TELEMETRY:
            continue
        pending[t] = m
        if t == "ATTITUDE":
            if m.time_boot_ms not in seen_ms:  # a held frame 0 is re-published
                seen_ms.add(m.time_boot_ms)
                frames.append(pending)
                answered = False
            pending = {}
    conn.close()
    out: dict[str, np.ndarray] = {}
    for t in (*TELEMETRY, COMMAND):
        msgs = [f.get(t) for f in frames]
        first = next((m for m in msgs if m is not None), None)
        if first is None:
            continue
        names = list(first.get_fieldnames())
        rows = np.full((len(msgs), len(names)), np.nan)
        for i, m in enumerate(msgs):
            if m is not None:
                rows[i] = [float(getattr(m, n)) for n in names]
        out[t] = rows
        out[f"{t}.fields"] = np.array(names)
    return out


def reference_path(name: str) -> Path:
    return DATA / f"lockstep_{name}.npz"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Record the reference traces (today's code).")
    ap.add_argument("--root", type=Path, default=REPO, help="checkout whose code flies")
    args = ap.parse_args(argv)
    DATA.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, config, seed in CASES:
            tlog = Path(tmp) / f"{name}.tlog"
            fly(config, seed, tlog, root=args.root.resolve())
            tr = trace(tlog)
            np.savez_compressed(reference_path(name), **tr)
            print(f"{name}: {len(tr['ATTITUDE'])} frames -> {reference_path(name)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
