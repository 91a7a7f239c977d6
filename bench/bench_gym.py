"""Benchmark: steps per second of bcpilot/Waypoints-v0 against raw vehicle stepping (issue 10).

Measured side by side in this one run, each after an untimed warm-up, with the same
fixed stick sequence (a gentle weave; an episode that ends is reset, its reset untimed
only in the vector case, where Gymnasium resets a finished sub-environment itself):

- ``raw``: ``sim_bridge.vehicle.Vehicle.step(u, 0.1)``, one 0.1 s control frame of JSBSim
  and a state snapshot, nothing else: the floor every backend stands on;
- ``inprocess``: the environment's in-process backend (the bridge's frame composed in
  this process, StatePipeline, reward);
- ``mavlink``: the environment over MAVLink (a lockstep ``python -m sim_bridge`` over
  loopback UDP; two processes per step);
- ``vector``: ``gymnasium.vector.AsyncVectorEnv`` of ``--envs`` (default 8) environments
  with ``--vector-backend`` (default inprocess), counted in environment steps per second.

It prints steps per second and the ratio of each to ``raw`` (the fraction of raw
stepping speed the layer keeps; the vector row can exceed 1 on a machine with spare cores).

Usage: python bench/bench_gym.py [--steps 2000] [--envs 8] [--vector-backend inprocess]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
os.chdir(REPO)

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import envs  # noqa: E402
from common.trackfile import load_track  # noqa: E402
from sim_bridge.aircraft import load_aircraft  # noqa: E402
from sim_bridge.vehicle import InitialCondition, Vehicle  # noqa: E402

WARMUP = 50


def sticks(k: int) -> np.ndarray:
    """The fixed stick sequence: a slow weave with a little back pressure."""
    return np.array([0.25 * np.sin(k / 15.0), 0.03, 0.0], dtype=np.float32)


def bench_raw(steps: int) -> float:
    track, origin = load_track(REPO / "configs/tracks/task1.yaml")
    v = Vehicle(load_aircraft("f16"), InitialCondition(lat_deg=origin.lat_deg,
                                                       lon_deg=origin.lon_deg))  # fmt: skip
    for k in range(WARMUP):
        v.step(sticks(k), 0.1)
    v.reset()
    t0 = time.perf_counter()
    for k in range(steps):
        if v.step(sticks(k), 0.1).crashed:
            v.reset()
    return steps / (time.perf_counter() - t0)


def bench_env(backend: str, steps: int) -> float:
    env = gym.make(envs.ENV_ID, task="task1", aircraft="f16", backend=backend)
    try:
        env.reset(seed=0)
        for k in range(WARMUP):
            env.step(sticks(k))
        env.reset(seed=1)
        elapsed, t0 = 0.0, time.perf_counter()
        for k in range(steps):
            _, _, term, trunc, _ = env.step(sticks(k))
            if term or trunc:
                elapsed += time.perf_counter() - t0
                env.reset()
                t0 = time.perf_counter()
        elapsed += time.perf_counter() - t0
    finally:
        env.close()
    return steps / elapsed


def bench_vector(backend: str, n_envs: int, steps: int) -> float:
    vec = gym.vector.AsyncVectorEnv(
        [lambda: gym.make(envs.ENV_ID, task="task1", backend=backend) for _ in range(n_envs)]
    )
    try:
        vec.reset(seed=0)
        for k in range(WARMUP):
            vec.step(np.tile(sticks(k), (n_envs, 1)))
        t0 = time.perf_counter()
        for k in range(steps):
            vec.step(np.tile(sticks(k), (n_envs, 1)))
        return n_envs * steps / (time.perf_counter() - t0)
    finally:
        vec.close()


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=2000, help="timed steps per row (default 2000)")
    p.add_argument("--envs", type=int, default=8, help="environments in the vector row (default 8)")
    p.add_argument("--vector-backend", choices=["inprocess", "mavlink"], default="inprocess",
                   help="backend of the vector row (default inprocess)")  # fmt: skip
    p.add_argument("--json", type=Path, help="write the results here")
    args = p.parse_args(argv)

    load0 = os.getloadavg()[0]
    rows = {
        "raw": bench_raw(args.steps),
        "inprocess": bench_env("inprocess", args.steps),
        "mavlink": bench_env("mavlink", args.steps),
        f"vector x{args.envs} ({args.vector_backend})": bench_vector(
            args.vector_backend, args.envs, max(1, args.steps // args.envs)
        ),
    }
    load1 = os.getloadavg()[0]
    print(f"machine: {cpu_model()}, {platform.platform()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}")  # fmt: skip
    print(f"date: {datetime.datetime.now().isoformat(timespec='minutes')}, load average "
          f"{load0:.1f} before, {load1:.1f} after")  # fmt: skip
    print(f"{args.steps} timed steps per row (vector: {max(1, args.steps // args.envs)} "
          f"vector steps), task 1, F-16, one 0.1 s frame a step\n")  # fmt: skip
    print(f"{'row':<26} {'steps/s':>9} {'/ raw':>7} {'sim s per wall s':>17}")
    for name, sps in rows.items():
        print(f"{name:<26} {sps:>9.0f} {sps / rows['raw']:>7.2f} {sps * 0.1:>17.0f}")
    if args.json:
        args.json.write_text(json.dumps({"steps": args.steps, "load": [load0, load1],
                                         "steps_per_s": rows}, indent=2))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
