"""Benchmark: training wall time (issues 4 and 18) and the dataset builder's tlog ingest.

1. Paper recipe (12-20x4-3 tanh MLP, MAE, Adam, lr 0.01*0.98^(e-1), 100 epochs,
   batch 16, input noise sigma/20) on about 10k kept rows (80 % trained), with
   the ``fast`` (default) and ``autograd`` engines in this run. Target: fast <= 20 s.
2. Ingest: messages per second of ``training.dataset.build_dataset`` on one
   tlog against pymavlink's bare parse (``recv_msg`` until EOF) of the same
   file, measured side by side. Target: >= 0.5x.
3. Ensemble (issue 18): one training of the default recipe on 17,600 rows, as issue 18
   found it (``configs/train/ablation/bcpilot_batch16.yaml``: 5 members, 100 epochs,
   batch 16, the old engine ``StepEngine``, one Python call per batch) against the
   default now (``configs/train/bcpilot.yaml``: batch 64 since 2026-12-18, a recipe
   change adopted on dev seeds, and the new engine ``FastEngine``, one TorchScript call
   per epoch), alternated ``--ensemble-repeats`` times in this process. The engines
   must give the same weights bit for bit: the old engine also trains the default once,
   and its weights and losses are compared with the new engine's. With ``--baseline
   DIR`` (an export of an older commit), also ``python -m training train --config
   configs/train/bcpilot.yaml`` end to end, a fresh process each, that tree's (its own
   recipe) and this one's alternated. ``--recipe-rows`` adds the new engine at batch 16
   (the engine's share of the gain) and 256. Target: >= 3x faster at the same loss.

By default the tlogs are synthesised (``training.synthlog``: bridge framing,
pymavlink encoding); ``--tlog FILE`` ingests a real recording and ``--data
FILE.npz`` trains the ensemble on a real dataset instead.
Usage: python bench/bench_training.py [--part paper|ensemble|all] [--tlog FILE]
       [--data FILE.npz] [--baseline DIR] [--recipe-rows] [--skip-autograd]
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from unittest import mock

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from pymavlink import mavutil  # noqa: E402

import training.fit as fit_module  # noqa: E402
from common.trackfile import load_track  # noqa: E402
from training.config import DatasetConfig, load_train_config  # noqa: E402
from training.datafile import Dataset, load_dataset, save_dataset  # noqa: E402
from training.dataset import build_dataset  # noqa: E402
from training.engines import FastEngine, StepEngine  # noqa: E402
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


# ---------------------------------------------------------------------------
# Ensemble training of the default recipe (issue 18)
# ---------------------------------------------------------------------------

BCPILOT = REPO / "configs" / "train" / "bcpilot.yaml"
BCPILOT_BATCH16 = REPO / "configs" / "train" / "ablation" / "bcpilot_batch16.yaml"  # issue 18's
ENGINES = {"old": StepEngine, "new": FastEngine}


class Timed:
    """An engine, plus the seconds spent in its ``train_epoch`` (the optimiser steps)."""

    def __init__(self, engine) -> None:
        self.engine, self.s = engine, 0.0

    def train_epoch(self, z, y, lr: float) -> float:
        t0 = time.perf_counter()
        loss = self.engine.train_epoch(z, y, lr)
        self.s += time.perf_counter() - t0
        return loss

    def sync_to_model(self) -> None:
        self.engine.sync_to_model()


def ensemble_time(
    ds: Dataset, engine: str, overrides: dict | None = None, config: Path = BCPILOT
) -> dict:
    """One training of ``config`` in this process: split, init, fit (optimiser steps,
    per-epoch shuffle and noise, the two per-epoch evaluations)."""
    cfg = load_train_config(str(config), overrides or {})
    t0, c0 = time.perf_counter(), time.process_time()
    set_determinism(cfg.threads)
    split = split_dataset(ds, cfg)
    gen = torch.Generator().manual_seed(cfg.seed)
    model = new_model(cfg, split, gen)
    made: list[Timed] = []

    def make(m, c):
        made.append(Timed(ENGINES[engine](m, c)))
        return made[-1]

    with mock.patch.object(fit_module, "make_engine", make):
        hist = fit(model, split, cfg, generator=gen, progress=False)
    return {
        "engine": engine, "config": str(config.relative_to(REPO)),
        "overrides": overrides or {}, "batch_size": cfg.batch_size,
        "train_rows": split.info["train"], "val_rows": split.info["val"],
        "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
        "steps_s": made[0].s, "train_loss": hist["train_loss"][-1],
        "val_loss": hist["val_loss"][-1],
        "weights": torch.cat([p.detach().flatten() for p in model.parameters()]),
    }  # fmt: skip


def cli_time(tree: Path, data: Path, out: Path, epochs: int) -> float:
    """Seconds of ``python -m training train`` (default recipe) run from ``tree``."""
    cmd = [sys.executable, "-m", "training", "train", str(data), "--config",
           "configs/train/bcpilot.yaml", "--out", str(out), "--no-progress",
           "--epochs", str(epochs)]  # fmt: skip
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=tree, check=True, capture_output=True)
    return time.perf_counter() - t0


def same_checkpoints(a: Path, b: Path) -> dict:
    """Whether two trainings' checkpoints hold the same weights bit for bit, and how far
    their per-epoch histories (``MODEL.history.json``) differ."""
    ca, cb = (torch.load(p, map_location="cpu", weights_only=True) for p in (a, b))
    sa, sb = ca["state_dict"], cb["state_dict"]
    weights = sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)
    ha, hb = (json.loads(p.with_suffix(".history.json").read_text()) for p in (a, b))
    rel = {}
    for k in ("train_loss", "train_clean_loss", "val_loss"):
        x, y = np.asarray(ha[k], dtype=float), np.asarray(hb[k], dtype=float)
        ok = np.isfinite(x) & np.isfinite(y)
        rel[k] = float(np.max(np.abs(x[ok] - y[ok]) / np.abs(y[ok]))) if ok.any() else 0.0
    return {"weights": bool(weights), "history_max_rel_diff": rel}


def ensemble_dataset(args: argparse.Namespace, tmp: Path) -> tuple[Dataset, str]:
    if args.data is not None:
        return subset(load_dataset(args.data), args.ensemble_rows), f"dataset {args.data}"
    track, origin = load_track(REPO / "configs" / "tracks" / "task1.yaml")
    path = tmp / "ensemble.tlog"
    frames = args.ensemble_rows + 400  # resample halves the frames, mirror doubles them
    write_synthetic_log(path, track, origin, episode_s=(frames / 10.0,),
                        rng=np.random.default_rng(0))  # fmt: skip
    cols, meta = build_dataset([path], DatasetConfig(), progress=False)
    return subset(Dataset(cols, meta), args.ensemble_rows), f"synthetic log, {frames} frames"


def _spread(xs: list[float]) -> str:
    return f"min {min(xs):.1f}, median {float(np.median(xs)):.1f}, max {max(xs):.1f}"


def run_ensemble(args: argparse.Namespace) -> dict:
    ep = {"epochs": args.epochs}
    with tempfile.TemporaryDirectory() as tmp:
        ds, source = ensemble_dataset(args, Path(tmp))
        runs = []
        for _ in range(args.ensemble_repeats):  # interleaved: the machine is shared
            runs += [ensemble_time(ds, "old", ep, BCPILOT_BATCH16), ensemble_time(ds, "new", ep)]
        twin = ensemble_time(ds, "old", ep)  # the default recipe on the old engine: same bits?
        rows = []
        if args.recipe_rows:
            rows = [ensemble_time(ds, "new", {**ep, "batch_size": b}) for b in (16, 256)]
        cli = {"old": [], "new": []}
        if args.baseline is not None:
            data = Path(tmp) / "ensemble.npz"
            save_dataset(data, ds.columns, ds.meta)
            for i in range(args.cli_repeats):  # the trees take turns at going first
                order = [("old", args.baseline), ("new", REPO)][:: 1 if i % 2 == 0 else -1]
                for name, tree in order:
                    cli[name].append(cli_time(tree, data, Path(tmp) / f"{name}.pt", args.epochs))
            cli["same"] = same_checkpoints(Path(tmp) / "old.pt", Path(tmp) / "new.pt")
    old = [r for r in runs if r["engine"] == "old"]
    new = [r for r in runs if r["engine"] == "new"]
    same = all(torch.equal(twin["weights"], n["weights"]) and twin["train_loss"] == n["train_loss"]
               and twin["val_loss"] == n["val_loss"] for n in new)  # fmt: skip
    r0 = runs[0]
    print(f"\nthe default recipe's ensemble training (5 members, {args.epochs} epochs) on "
          f"{r0['train_rows'] + r0['val_rows']} rows ({source}): {r0['train_rows']} train / "
          f"{r0['val_rows']} val; one training each, in this process, alternated:")  # fmt: skip
    print("  run                                   batch  wall s   cpu s  steps s  final train loss"
          "  final val loss")  # fmt: skip
    names = {"old": "issue 18's: StepEngine, batch 16", "new": "today's: FastEngine, batch 64"}
    for r in runs + [twin] + rows:
        name = names[r["engine"]]
        if r is twin:
            name = "StepEngine, today's recipe"
        elif r in rows:
            name = f"FastEngine, batch {r['batch_size']} (row)"
        print(f"  {name:36s} {r['batch_size']:6d} {r['wall_s']:7.1f} {r['cpu_s']:7.1f} "
              f"{r['steps_s']:8.1f}  {r['train_loss']:16.6f} {r['val_loss']:15.6f}")  # fmt: skip
    ratio = min(r["wall_s"] for r in old) / min(r["wall_s"] for r in new)
    print(f"  issue 18's wall s: {_spread([r['wall_s'] for r in old])}; today's: "
          f"{_spread([r['wall_s'] for r in new])}")  # fmt: skip
    print(f"  issue 18's / today's: {ratio:.2f}x wall (best of each), "
          f"{min(r['cpu_s'] for r in old) / min(r['cpu_s'] for r in new):.2f}x cpu; steps "
          f"{min(r['steps_s'] for r in old) / min(r['steps_s'] for r in new):.2f}x; final val loss "
          f"{old[0]['val_loss']:.6f} -> {new[0]['val_loss']:.6f}")  # fmt: skip
    print(f"  old and new engine on today's recipe, same weights and losses bit for bit: "
          f"{'yes' if same else 'NO'}")  # fmt: skip
    print(
        f"  target >= 3x at the same loss: "
        f"{'met' if ratio >= 3 and new[0]['val_loss'] <= old[0]['val_loss'] else 'NOT met'}"
    )
    if cli["old"]:
        c = min(cli["old"]) / min(cli["new"])
        print(f"  python -m training train, end to end (fresh process: imports, data, fit, "
              f"checkpoint, plot): {args.baseline}: {_spread(cli['old'])} s; this tree: "
              f"{_spread(cli['new'])} s; {c:.2f}x")  # fmt: skip
        same_cli = cli["same"]
        diffs = ", ".join(f"{k} {v:.1e}" for k, v in same_cli["history_max_rel_diff"].items())
        print(f"  the two trees' checkpoints: same weights bit for bit: "
              f"{'yes' if same_cli['weights'] else 'NO'}; history, largest relative "
              f"difference per epoch: {diffs}")  # fmt: skip
    for r in runs + [twin] + rows:
        r.pop("weights")
    return {"runs": runs, "twin": twin, "recipe_rows": rows, "cli": cli, "same_weights": same,
            "ratio": ratio}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--part", choices=["paper", "ensemble", "all"], default="all",
                   help="paper: the paper recipe and the ingest; ensemble: issue 18's row")  # fmt: skip
    p.add_argument("--tlog", type=Path, help="a real tlog to ingest (default: synthesise one)")
    p.add_argument("--frames", type=int, default=13644,
                   help="frames of the synthetic log (default 13644, the paper's raw count)")  # fmt: skip
    p.add_argument("--epochs", type=int, default=100, help="training epochs (default 100)")
    p.add_argument("--train-samples", type=int, default=9506,
                   help="kept rows to train on, a seeded subset (default 9506, the paper's N)")  # fmt: skip
    p.add_argument("--repeats", type=int, default=3, help="ingest repeats, best of (default 3)")
    p.add_argument("--skip-autograd", action="store_true", help="time only the fast engine")
    p.add_argument("--data", type=Path, help="a dataset to train the ensemble on (default: "
                   "built from a synthetic log)")  # fmt: skip
    p.add_argument("--ensemble-rows", type=int, default=17600,
                   help="kept rows for the ensemble, a seeded subset (default 17600)")  # fmt: skip
    p.add_argument("--ensemble-repeats", type=int, default=2,
                   help="old/new ensemble trainings, alternated (default 2 of each)")  # fmt: skip
    p.add_argument("--recipe-rows", action="store_true",
                   help="also the new engine at batch 16 and 256 (the engine alone; a row)")  # fmt: skip
    p.add_argument("--baseline", type=Path, help="a source tree of an older commit (git "
                   "archive): also time the training CLI there and here")  # fmt: skip
    p.add_argument("--cli-repeats", type=int, default=1, help="CLI runs each (default 1)")
    p.add_argument("--json", type=Path, help="write the results here")
    args = p.parse_args(argv)

    print(f"machine: {platform.processor() or platform.machine()}, {platform.platform()}, "
          f"torch {torch.__version__}, {torch.get_num_threads()} thread(s) before the "
          f"config's")  # fmt: skip
    results: dict = {}
    if args.part in ("paper", "all"):
        results["paper"] = run_paper(args)
    if args.part in ("ensemble", "all"):
        results["ensemble"] = run_ensemble(args)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2, default=str))
    return 0


def run_paper(args: argparse.Namespace) -> dict:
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
    return {"ingest": ing, "train": runs, "counts": c}


if __name__ == "__main__":
    sys.exit(main())
