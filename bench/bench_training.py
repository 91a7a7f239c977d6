"""Benchmark: the paper's training recipe and the dataset builder's tlog ingest (issue 4).

1. Training wall time: the paper recipe (12-20x4-3 tanh MLP, MAE, Adam, lr
   0.01*0.98^(e-1), 100 epochs, batch 16, input noise sigma/20) on a dataset of
   about 10k kept rows (80 % trained), with both engines in this run:
   ``fast`` (the default) and ``autograd`` (torch.autograd + torch.optim.Adam).
   Target: fast <= 20 s.
2. Ingest: messages per second of ``training.dataset.build_dataset`` on one
   tlog against pymavlink's bare parse (``recv_msg`` until EOF) of the same
   file, measured side by side. Target: >= 0.5x.

By default the tlog is synthesised (``training.synthlog``: bridge framing,
pymavlink encoding); ``--tlog FILE`` measures a real recording instead.
Usage: python bench/bench_training.py [--tlog FILE] [--frames 13644] [--skip-autograd]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from common.trackfile import load_track  # noqa: E402
from training.config import DatasetConfig, load_train_config  # noqa: E402
from training.datafile import Dataset  # noqa: E402
from training.dataset import build_dataset  # noqa: E402
from training.fit import fit, set_determinism, split_dataset  # noqa: E402
from training.synthlog import write_synthetic_log  # noqa: E402
from training.train import new_model  # noqa: E402


def bare_parse(path: Path) -> tuple[int, float]:
    """(messages, seconds) for pymavlink reading every message of the log."""
    t0 = time.perf_counter()
    conn = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    n = 0
    while conn.recv_msg() is not None:
        n += 1
    conn.close()
    return n, time.perf_counter() - t0


def ingest(path: Path, repeats: int) -> dict:
    bare, build = [], []
    n_msgs = None
    for _ in range(repeats):  # interleaved, best of N: the machine is shared
        n_msgs, t = bare_parse(path)
        bare.append(t)
        t0 = time.perf_counter()
        cols, meta = build_dataset([path], DatasetConfig(), progress=False)
        build.append(time.perf_counter() - t0)
    tb, td = min(bare), min(build)
    return {
        "tlog": str(path),
        "messages": n_msgs,
        "samples": meta["counts"]["raw_samples"],
        "bare_parse_s": tb,
        "builder_s": td,
        "bare_msgs_per_s": n_msgs / tb,
        "builder_msgs_per_s": n_msgs / td,
        "ratio": tb / td,
        "columns": cols,
        "meta": meta,
    }


def subset(ds: Dataset, n_rows: int) -> Dataset:
    """Keep ``n_rows`` of the dataset's kept rows (a seeded uniform subset)."""
    kept = ds.columns["kept"].copy()
    idx = np.flatnonzero(kept)
    if len(idx) > n_rows:
        kept[np.random.default_rng(0).choice(idx, len(idx) - n_rows, replace=False)] = False
    return Dataset(dict(ds.columns, kept=kept), ds.meta)


def train_time(ds: Dataset, engine: str, epochs: int, *, members: int = 1) -> dict:
    overrides = {"engine": engine, "epochs": epochs, "model": {"members": members}}
    cfg = load_train_config(str(REPO / "configs" / "train" / "paper.yaml"), overrides)
    set_determinism(cfg.threads)
    split = split_dataset(ds, cfg)
    gen = torch.Generator().manual_seed(cfg.seed)
    model = new_model(cfg, split, gen)
    t0 = time.perf_counter()
    hist = fit(model, split, cfg, generator=gen, progress=False)
    dt = time.perf_counter() - t0
    steps = epochs * -(-split.info["train"] // cfg.batch_size)
    return {
        "engine": engine,
        "epochs": epochs,
        "train_rows": split.info["train"],
        "val_rows": split.info["val"],
        "optimizer_steps": steps,
        "wall_s": dt,
        "us_per_step": dt / steps * 1e6,
        "final_val_loss": hist["val_loss"][-1],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tlog", type=Path, help="a real tlog to ingest (default: synthesise one)")
    p.add_argument("--frames", type=int, default=13644,
                   help="frames of the synthetic log (default 13644, the paper's raw count)")  # fmt: skip
    p.add_argument("--epochs", type=int, default=100, help="training epochs (default 100)")
    p.add_argument("--train-samples", type=int, default=9506,
                   help="kept rows to train on, a seeded subset (default 9506, the paper's N)")  # fmt: skip
    p.add_argument("--repeats", type=int, default=3, help="ingest repeats, best of (default 3)")
    p.add_argument("--skip-autograd", action="store_true", help="time only the fast engine")
    p.add_argument("--json", type=Path, help="write the results here")
    args = p.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        path = args.tlog
        if path is None:
            track, origin = load_track(REPO / "configs" / "tracks" / "task1.yaml")
            path = Path(tmp) / "synthetic.tlog"
            write_synthetic_log(path, track, origin, episode_s=(args.frames / 10.0,),
                                rng=np.random.default_rng(0))  # fmt: skip
        ing = ingest(path, args.repeats)
    ds = subset(Dataset(ing.pop("columns"), ing.pop("meta")), args.train_samples)
    runs = [train_time(ds, "fast", args.epochs)]
    if not args.skip_autograd:
        runs.append(train_time(ds, "autograd", args.epochs))

    print(f"machine: {platform.processor() or platform.machine()}, {platform.platform()}, "
          f"torch {torch.__version__}, {torch.get_num_threads()} thread(s)")  # fmt: skip
    print(f"\ntlog ingest ({'real' if args.tlog else 'synthetic'} log, {ing['messages']} messages, "
          f"{ing['samples']} samples), best of {args.repeats}:")  # fmt: skip
    print(
        f"  pymavlink bare parse   {ing['bare_msgs_per_s']:10.0f} msg/s  ({ing['bare_parse_s']:.2f} s)"
    )
    print(
        f"  dataset builder        {ing['builder_msgs_per_s']:10.0f} msg/s  ({ing['builder_s']:.2f} s)"
    )
    print(f"  builder / bare         {ing['ratio']:10.2f} x   (target >= 0.5)")
    c = ds.meta["counts"]
    print(f"\npaper recipe: {c['raw_samples']} raw -> {c['after_resample']} resampled -> "
          f"{c['after_mirror']} with mirror -> {int(ds.columns['kept'].sum())} used; "
          f"{runs[0]['train_rows']} train / "
          f"{runs[0]['val_rows']} val, {args.epochs} epochs, batch 16:")  # fmt: skip
    for r in runs:
        print(f"  {r['engine']:9s} {r['wall_s']:7.2f} s  {r['us_per_step']:6.0f} us/step  "
              f"{r['optimizer_steps']} steps  final val MAE {r['final_val_loss']:.4f}")  # fmt: skip
    if len(runs) == 2:
        print(f"  fast / autograd speed-up {runs[1]['wall_s'] / runs[0]['wall_s']:.2f} x")
    print(
        f"  target: fast <= 20 s at 100 epochs -> {'met' if runs[0]['wall_s'] <= 20 else 'NOT met'}"
    )
    if args.json:
        args.json.write_text(json.dumps({"ingest": ing, "train": runs, "counts": c}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
