"""Benchmark: the ensemble lever's cost (issue 8, "variance reduction").

Measured side by side in one run, against a single network:

1. Numpy inference per call of the exported policy (what the companion runs at
   10 Hz): one 12-20x4-3 network against an ensemble of M of them evaluated as one
   wide block-diagonal network. Target: <= 20 us per call for the default ensemble.
2. Training wall time of the paper recipe (fast engine) for one network and for M
   members trained at once with batched matrix products, on the same rows.

Usage: python bench/bench_ensemble.py [--members 5] [--epochs 20] [--train-samples 9506]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import timeit
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from bench_training import subset, train_time  # noqa: E402

from common.trackfile import load_track  # noqa: E402
from flightmath.mlp import NumpyMLP  # noqa: E402
from training.config import DatasetConfig  # noqa: E402
from training.datafile import Dataset  # noqa: E402
from training.dataset import build_dataset  # noqa: E402
from training.synthlog import write_synthetic_log  # noqa: E402

SIZES = [12, 20, 20, 20, 20, 3]


def random_policy(members: int, seed: int = 0) -> NumpyMLP:
    rng = np.random.default_rng(seed)
    lead = () if members == 1 else (members,)
    ws = [rng.normal(0, 0.4, (*lead, o, i)) for i, o in zip(SIZES[:-1], SIZES[1:], strict=True)]
    bs = [rng.normal(0, 0.1, (*lead, o)) for o in SIZES[1:]]
    low, high = -np.full(12, 3.0), np.full(12, 3.0)
    return NumpyMLP(ws, bs, activation="tanh", output="clip", input_mean=np.zeros(12),
                    input_std=np.ones(12), input_range=(low, high))  # fmt: skip


def inference_us(net: NumpyMLP, n: int = 50_000) -> float:
    x = np.random.default_rng(1).normal(0, 0.5, 12)
    return min(timeit.repeat(lambda: net(x), number=n, repeat=5)) / n * 1e6


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--members", type=int, default=5, help="ensemble size (default 5)")
    p.add_argument("--epochs", type=int, default=20, help="training epochs timed (default 20)")
    p.add_argument("--train-samples", type=int, default=9506,
                   help="kept rows to train on (default 9506, the paper's N)")  # fmt: skip
    p.add_argument("--json", type=Path, help="write the results here")
    args = p.parse_args(argv)

    inf = {m: inference_us(random_policy(m)) for m in (1, args.members)}
    with tempfile.TemporaryDirectory() as tmp:
        track, origin = load_track(REPO / "configs" / "tracks" / "task1.yaml")
        path = Path(tmp) / "synthetic.tlog"
        write_synthetic_log(path, track, origin, episode_s=(1364.4,), rng=np.random.default_rng(0))
        cols, meta = build_dataset([path], DatasetConfig(), progress=False)
    ds = subset(Dataset(cols, meta), args.train_samples)
    train = {m: train_time(ds, "fast", args.epochs, members=m) for m in (1, args.members)}

    m = args.members
    print(f"machine: {platform.processor() or platform.machine()}, {platform.platform()}, "
          f"torch {torch.__version__}, {torch.get_num_threads()} thread(s)")  # fmt: skip
    print("\nnumpy policy inference per call (best of 5 x 50,000):")
    print(f"  1 network            {inf[1]:6.2f} us")
    print(f"  ensemble of {m:<2d}       {inf[m]:6.2f} us   ratio {inf[m] / inf[1]:.2f} x   "
          f"(target <= 20 us: {'met' if inf[m] <= 20 else 'NOT met'})")  # fmt: skip
    print(f"\ntraining, fast engine, {train[1]['train_rows']} rows, {args.epochs} epochs:")
    print(f"  1 network            {train[1]['wall_s']:6.2f} s")
    print(f"  ensemble of {m:<2d}       {train[m]['wall_s']:6.2f} s   ratio "
          f"{train[m]['wall_s'] / train[1]['wall_s']:.2f} x  (M separate trainings: {m:.2f} x)")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps({"inference_us": inf, "train": train}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
