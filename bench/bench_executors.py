"""Benchmark: flights per minute with the local executor and with embedded Ray (issue 11).

The same batch of flights (the synthetic expert on task 3, ``--waypoints`` waypoints
each, seeds 0..N-1: real bridge + companion pairs over UDP in lockstep) is flown, in
this one run, by:

- ``local`` with 1 and 2 workers (the process pool every command uses by default);
- ``ray`` embedded on this machine (``ray.init`` with its cores), with 1 and 2 tasks in
  flight (``--workers``). Ray's start-up is timed apart: a study pays it once.

Two untimed warm-up flights go first (cold file caches), then the four batches interleaved.

It prints flights per minute for each, the ratio ray / local at the same worker count
(target: Ray within 10 % of local, ratio >= 0.9), and the scaling from 1 to 2 workers.
The per-flight results must be identical between executors (checked here too).

Usage: python bench/bench_executors.py [--flights 8] [--waypoints 2] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
os.chdir(REPO)

from training.experiments.evaluate import evaluation_specs, run_many  # noqa: E402
from training.experiments.executors import ExecutorConfig  # noqa: E402

SAME = ("completed", "waypoints_passed", "passing_distances_m", "d_bar_m")


def batch(out_dir: Path, flights: int, waypoints: int):
    return evaluation_specs(pilot="expert", task="task3", out_dir=out_dir, runs=flights,
                            seed0=0, waypoints=waypoints)  # fmt: skip


def timed(kind: str, workers: int, out_dir: Path, args) -> dict:
    specs = batch(out_dir, args.flights, args.waypoints)
    t0 = time.perf_counter()
    runs = run_many(specs, workers=workers, progress=False,
                    executor=ExecutorConfig(kind=kind))  # fmt: skip
    wall = time.perf_counter() - t0
    return {"executor": kind, "workers": workers, "flights": len(runs), "wall_s": wall,
            "flights_per_min": 60 * len(runs) / wall,
            "results": [{k: r.get(k) for k in SAME} for r in runs]}  # fmt: skip


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--flights", type=int, default=8, help="flights per batch (default 8)")
    p.add_argument("--waypoints", type=int, default=2, help="waypoints per flight (default 2)")
    p.add_argument("--json", type=Path, help="write the results here")
    args = p.parse_args(argv)

    import ray

    os.environ.setdefault("RAY_worker_niceness", "0")
    t0 = time.perf_counter()
    ray.init(num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=False)
    ray.get(ray.remote(lambda: 0).remote())  # a worker is up
    ray_start_s = time.perf_counter() - t0

    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-exec-") as tmp:
        # warm-up, not timed: the first flights of a run read JSBSim's files from a cold cache
        timed("local", 2, Path(tmp) / "warm", argparse.Namespace(flights=2, waypoints=1))
        for workers in (1, 2):  # interleaved: the machine is shared
            for kind in ("local", "ray"):
                rows.append(timed(kind, workers, Path(tmp) / f"{kind}{workers}", args))
    ray.shutdown()
    by = {(r["executor"], r["workers"]): r for r in rows}
    same = all(r["results"] == rows[0]["results"] for r in rows)

    print(f"machine: {platform.processor() or platform.machine()}, {platform.platform()}, "
          f"{os.cpu_count()} cores; Ray {ray.__version__}")  # fmt: skip
    print(f"batch: {args.flights} expert flights on task 3, {args.waypoints} waypoints each")
    print(f"embedded Ray start-up (once per process): {ray_start_s:.1f} s")
    print(f"\n{'executor':<8} {'workers':>7} {'wall s':>8} {'flights/min':>12} {'ray/local':>10}")
    for r in rows:
        ratio = ""
        if r["executor"] == "ray":
            ratio = f"{r['flights_per_min'] / by[('local', r['workers'])]['flights_per_min']:.2f}"
        print(f"{r['executor']:<8} {r['workers']:>7} {r['wall_s']:>8.1f} "
              f"{r['flights_per_min']:>12.1f} {ratio:>10}")  # fmt: skip
    for kind in ("local", "ray"):
        s = by[(kind, 2)]["flights_per_min"] / by[(kind, 1)]["flights_per_min"]
        print(f"scaling {kind}: 2 workers / 1 worker = {s:.2f} x")
    worst = min(by[("ray", w)]["flights_per_min"] / by[("local", w)]["flights_per_min"]
                for w in (1, 2))  # fmt: skip
    print(f"target: ray within 10 % of local -> {'met' if worst >= 0.9 else 'NOT met'} "
          f"(worst ratio {worst:.2f})")  # fmt: skip
    print(f"per-flight results identical across executors and worker counts: {same}")
    if args.json:
        args.json.write_text(json.dumps({"ray_start_s": ray_start_s, "rows": rows}, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
