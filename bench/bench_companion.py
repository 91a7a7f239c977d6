"""Benchmark: the companion's decision latency and numpy policy inference (issue 3 "Benchmark").

1. Decision latency, ATTITUDE receipt -> RC_CHANNELS_OVERRIDE sent, measured by
   the real ``python -m companion`` process (perf_counter at the moment the
   parsed ATTITUDE is in hand, and right after the override's sendto), flying
   against the real bridge in lockstep on loopback for >= 10,000 frames, for
   the expert and for a bc policy file (12-20-20-20-20-3, tanh). Target:
   p99 <= 1 ms. The companion reports the numbers in its ``--summary`` JSON.
2. Policy inference per call: ``flightmath.mlp.NumpyMLP`` on one state
   (the flight-time path) beside torch's ``nn.Sequential`` on the same weights
   (CPU, no_grad, one sample) for scale. Target: numpy <= 20 us.

Usage: python bench/bench_companion.py [--frames 10000] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(REPO), str(REPO / "tests")]

from bridge_fixture import start_bridge, stop_bridge  # noqa: E402

from common.policy_file import load_policy_file, save_policy_file  # noqa: E402
from flightmath.features import feature_spec  # noqa: E402

SIZES = [12, 20, 20, 20, 20, 3]
LATENCY_TARGET_MS = 1.0
INFERENCE_TARGET_US = 20.0


def make_policy_file(path: Path, seed: int = 0) -> Path:
    """A network of the paper's shape (12-20-20-20-20-3, tanh) that flies: random weights
    everywhere except one path that acts as a wings-leveller (aileron = -3 roll_n - 0.3
    roll_rate) and pitch holder (elevator = -5 (pitch_n - 0.006) - 0.5 pitch_rate), in tanh's
    linear range, so 10,000 frames end neither in a spiral nor a
    crash. The compute per call is that of any network of this shape."""
    rng = np.random.default_rng(seed)
    ws = [rng.normal(0, 0.3, (o, i)) for i, o in zip(SIZES[:-1], SIZES[1:], strict=True)]
    bs = [np.zeros(o) for o in SIZES[1:]]
    ws[0][0:2, :] = 0.0
    ws[0][0, 1], ws[0][0, 2] = 1.0, 0.1  # unit 0: roll_n, roll_rate
    ws[0][1, 0], ws[0][1, 3], bs[0][1] = 1.0, 0.1, -0.006  # unit 1: pitch_n - 1.1 deg, pitch rate
    for w in ws[1:-1]:
        w[0:2, :] = 0.0
        w[:, 0:2] = 0.0
        w[0, 0] = w[1, 1] = 1.0
    ws[-1][:] = 0.0
    ws[-1][0, 0], ws[-1][1, 1] = -3.0, -5.0
    save_policy_file(
        path,
        weights=ws,
        biases=bs,
        activation="tanh",
        output="clip",
        input_mean=np.zeros(12),
        input_std=np.ones(12),
        meta={"feature_spec": feature_spec(), "note": "bench: random weights + wings leveller"},
    )
    return path


def companion_latency(pilot: str, frames: int, workdir: Path) -> dict:
    proc, port = start_bridge(
        "--clock", "lockstep", "--mission", "configs/tracks/task1.yaml", "--log-level", "WARNING"
    )
    summary = workdir / f"summary-{pilot.split(':')[0]}.json"
    try:
        t0 = time.perf_counter()
        r = subprocess.run(
            [sys.executable, "-m", "companion", "--connect", f"udp:127.0.0.1:{port}",
             "--pilot", pilot, "--track", "configs/tracks/task1.yaml",
             "--duration", f"{frames / 10.0:.1f}", "--summary", str(summary), "--quiet"],
            cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True,
            text=True, timeout=1800,
        )  # fmt: skip
        wall_s = time.perf_counter() - t0
    finally:
        stop_bridge(proc)
    if r.returncode != 0:
        raise SystemExit(f"companion failed ({r.returncode}): {r.stderr[-2000:]}")
    s = json.loads(summary.read_text())
    lat = s["latency_ms"]
    return {
        "pilot": pilot.split(":")[0],
        "frames": lat["n"],
        "p50_ms": lat["p50"],
        "p99_ms": lat["p99"],
        "max_ms": lat["max"],
        "wall_s": wall_s,
        "exit_reason": s["exit_reason"],
    }


def inference_us(path: Path, n: int = 50_000) -> dict:
    net, _ = load_policy_file(path)
    x = np.random.default_rng(1).normal(0, 0.5, 12)
    numpy_us = min(timeit.repeat(lambda: net(x), number=n, repeat=5)) / n * 1e6
    out = {"numpy_us": numpy_us}
    try:
        import torch

        torch.set_num_threads(1)
        layers = []
        for i, (w, b) in enumerate(zip(net.weights, net.biases, strict=True)):
            lin = torch.nn.Linear(w.shape[1], w.shape[0]).double()
            with torch.no_grad():
                lin.weight.copy_(torch.from_numpy(w))
                lin.bias.copy_(torch.from_numpy(b))
            layers += [lin] + ([torch.nn.Tanh()] if i < len(net.weights) - 1 else [])
        seq = torch.nn.Sequential(*layers, torch.nn.Hardtanh())
        xt = torch.from_numpy(x)

        def torch_call():
            with torch.no_grad():
                return seq(xt)

        m = n // 10
        out["torch_us"] = min(timeit.repeat(torch_call, number=m, repeat=5)) / m * 1e6
        np.testing.assert_allclose(net(x), torch_call().numpy(), atol=1e-6)
    except ImportError:
        out["torch_us"] = None
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--frames", type=int, default=10_000, help="frames per latency run (>= 10000)")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        policy = make_policy_file(work / "bench_policy.npz")
        inf = inference_us(policy)
        runs = [
            companion_latency("expert", args.frames, work),
            companion_latency(f"bc:{policy}", args.frames, work),
        ]
    machine = (
        f"{platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs"
    )
    print(
        f"companion benchmark, {time.strftime('%Y-%m-%d')}, {machine}, Python {platform.python_version()}"
    )
    print(f"{'quantity':<44}{'measured':>12}{'target':>12}  ok")
    for r in runs:
        for q in ("p50", "p99"):
            v = r[f"{q}_ms"]
            ok = "yes" if q != "p99" or v <= LATENCY_TARGET_MS else "NO"
            tgt = f"<= {LATENCY_TARGET_MS:g} ms" if q == "p99" else "-"
            label = f"latency {q}, {r['pilot']} ({r['frames']} frames)"
            print(f"{label:<44}{v:>9.3f} ms{tgt:>12}  {ok if q == 'p99' else ''}")
    ok = "yes" if inf["numpy_us"] <= INFERENCE_TARGET_US else "NO"
    print(
        f"{'policy inference per call, numpy':<44}{inf['numpy_us']:>9.2f} us{'<= 20 us':>12}  {ok}"
    )
    if inf["torch_us"] is not None:
        print(f"{'  same network in torch (for scale)':<44}{inf['torch_us']:>9.2f} us{'-':>12}")
        print(f"{'  numpy / torch':<44}{inf['numpy_us'] / inf['torch_us']:>12.2f}")
    if args.json:
        Path(args.json).write_text(
            json.dumps({"machine": machine, "latency": runs, "inference": inf}, indent=2)
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
