"""Benchmark: a batch of flights over MAVLink against the same batch in process (issue 18, lever 4).

What a study's stage does with its flights: ``evaluate.run_many`` flies N specs in a
pool of W workers, once with ``ExecutorConfig(flights="mavlink")`` (two processes and
UDP per flight) and once with ``flights="inprocess"`` (``training/experiments/inprocess.py``),
alternating, ``--repeat`` times. It prints each batch's wall time, the CPU time of every
process it used (``getrusage`` of the waited-for children: pool workers, bridges,
companions) and the ratios of the two paths in the same repeat, and checks that both
paths gave the same flights (the same passes and d-bar, run by run). No MAVLink check
runs here (``mavlink_check=0``): it would fly the checked flight twice.

Usage: python bench/bench_paths.py [--flights 4] [--workers 2] [--laps 1] [--repeat 2]
       [--pilot expert] [--track configs/tracks/task1.yaml] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from training.experiments import evaluate  # noqa: E402
from training.experiments.executors import ExecutorConfig  # noqa: E402
from training.experiments.rollout import EpisodeSpec  # noqa: E402

PATHS = ("mavlink", "inprocess")


def _cpu_children_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def batch(path: str, args, out: Path) -> dict:
    specs = [EpisodeSpec(name=f"{path}{i}", out_dir=str(out / path), pilot=args.pilot,
                         track=args.track, seed=args.seed + i, laps=args.laps,
                         bridge_config=args.bridge_config) for i in range(args.flights)]  # fmt: skip
    t0, c0 = time.monotonic(), _cpu_children_s()
    runs = evaluate.run_many(specs, workers=args.workers, progress=False,
                             executor=ExecutorConfig(flights=path, mavlink_check=0))  # fmt: skip
    wall, cpu = time.monotonic() - t0, _cpu_children_s() - c0
    sim_s = sum(r.get("sim_s") or 0.0 for r in runs)
    return {"path": path, "wall_s": wall, "cpu_s": cpu, "sim_s": sim_s,
            "results": [(r["exit_reason"], r["passing_distances_m"]) for r in runs]}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--flights", type=int, default=4, help="flights per batch (default 4)")
    ap.add_argument("--workers", type=int, default=2, help="pool workers (default 2)")
    ap.add_argument("--laps", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--pilot", default="expert", help="expert | bc:POLICY.npz")
    ap.add_argument("--track", default="configs/tracks/task1.yaml")
    ap.add_argument("--seed", type=int, default=10)
    ap.add_argument("--bridge-config", default="configs/bridge/eval.yaml")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args(argv)
    os.chdir(REPO)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-paths-") as tmp:
        for i in range(args.repeat):
            pair = {p: batch(p, args, Path(tmp) / f"r{i}") for p in PATHS}
            same = pair["mavlink"]["results"] == pair["inprocess"]["results"]
            rows.append({**pair, "same_flights": same})
            m, n = pair["mavlink"], pair["inprocess"]
            print(f"[{i + 1}/{args.repeat}] mavlink {m['wall_s']:6.1f} s wall {m['cpu_s']:6.1f} s "
                  f"CPU | in process {n['wall_s']:6.1f} s wall {n['cpu_s']:6.1f} s CPU | "
                  f"{m['wall_s'] / n['wall_s']:.2f}x wall, {m['cpu_s'] / n['cpu_s']:.2f}x CPU; "
                  f"same flights: {same}", flush=True)  # fmt: skip
    print(f"\nmachine: {platform.machine()}, {os.cpu_count()} CPUs, Python "
          f"{platform.python_version()}, {time.strftime('%Y-%m-%d %H:%M %Z')}; {args.flights} "
          f"flights x {args.laps} lap(s) of {args.track}, pilot {args.pilot}, {args.workers} workers")  # fmt: skip
    for key, what in (("wall_s", "wall"), ("cpu_s", "CPU")):
        ratios = sorted(r["mavlink"][key] / r["inprocess"][key] for r in rows)
        print(f"in process vs MAVLink, {what}: {ratios[len(ratios) // 2]:.2f}x faster "
              f"(range {ratios[0]:.2f}-{ratios[-1]:.2f})")  # fmt: skip
    sim = rows[0]["mavlink"]["sim_s"]
    print(f"simulated s per batch: {sim:.0f}; every repeat flew the same flights both ways: "
          f"{all(r['same_flights'] for r in rows)}")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0 if all(r["same_flights"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
