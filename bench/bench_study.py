"""Benchmark: wall time of the reliability study on this machine (issue 8).

Runs ``python -m training study`` (default: configs/study/default.yaml, K = 5
demonstration sets x N = 4 seeds x tasks 1-3, every stage from scratch with
``--fresh``) into a temporary folder and prints each stage's wall time, the
total against the 15-minute target (ratio = total / 900 s, <= 1 meets it), the
flights flown and their rate, and which stage dominates.

With ``--root`` (repeatable) the same study runs from each checkout in turn (a git
worktree of the baseline commit, then this one) and the stages are printed side by
side with their ratio and each stage's utilisation (CPU time over wall x cores, from
``utilisation.json`` where the checkout writes it).

With ``--both-orders`` the roots run in order and then in reverse order, and each root's
stages are also averaged over its two runs: a VM that slows over minutes of load (the second
of two back-to-back runs 20-25 % slower whatever its code, BENCHMARKS.md, 2026-12-25) then
weighs on every root alike.

With one ``--config`` per ``--root`` each checkout runs its own study config (a recipe
change: the baseline's default recipe against this checkout's).

Usage: python bench/bench_study.py [--config configs/study/default.yaml] [--seeds dev|report]
       [--root /tmp/base --root .] [--both-orders] [--keep DIR] [--json FILE]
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
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TARGET_S = 15 * 60


def run_one(root: Path, config: Path, seeds: str, run_dir: Path, extra: list[str]) -> dict:
    """One study from checkout ``root`` (its own code, ``config`` for all); its figures."""
    cmd = [sys.executable, "-m", "training", "study", "--config", str(config), "--seeds", seeds,
           "--run-dir", str(run_dir), "--fresh", *extra]  # fmt: skip
    print(f"$ (cd {root}) " + " ".join(cmd), flush=True)
    env = dict(os.environ, PYTHONPATH=str(root))
    t0 = time.monotonic()
    res = subprocess.run(cmd, cwd=root, env=env, stdout=subprocess.DEVNULL)
    total = time.monotonic() - t0
    if res.returncode != 0:
        raise RuntimeError(f"study from {root} failed with exit code {res.returncode}")
    timings = json.loads((run_dir / "timings.json").read_text())
    util = run_dir / "utilisation.json"
    return {"root": str(root), "total_s": total, "timings": timings,
            "utilisation": json.loads(util.read_text()) if util.is_file() else {},
            "flights": json.loads((run_dir / "flights.json").read_text())["flights"]}  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--config", action="append",
                    help="study config (read from this checkout; default "
                         "configs/study/default.yaml): once for every root, or once per --root "
                         "in the same order, when a recipe change makes each checkout's "
                         "default another recipe")  # fmt: skip
    ap.add_argument("--seeds", choices=["dev", "report"], default="dev",
                    help="seed range (default dev: a benchmark is not a figure)")  # fmt: skip
    ap.add_argument("--root", type=Path, action="append",
                    help="checkout whose code runs the study (repeatable, run in turn: a git "
                         "worktree of the baseline commit first, then this one); default: this")  # fmt: skip
    ap.add_argument("--extra", default="", help="more study arguments for every root")
    ap.add_argument("--keep", default=None, help="keep the run folders here (default: temporary)")
    ap.add_argument("--both-orders", action="store_true",
                    help="run the roots in order, then in reverse order, and compare each "
                         "root's mean over its two runs (a machine that slows over minutes "
                         "then penalises every root alike)")  # fmt: skip
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args()
    roots = [r.resolve() for r in (args.root or [REPO])]
    names = args.config or ["configs/study/default.yaml"]
    if len(names) not in (1, len(roots)):
        ap.error(f"--config: give one for every root or one per --root ({len(roots)}), "
                 f"not {len(names)}")  # fmt: skip
    per_root = names if len(names) == len(roots) else names * len(roots)
    configs = {str(r): (REPO / c).resolve() for r, c in zip(roots, per_root, strict=True)}
    order = roots + roots[::-1] if args.both_orders else roots
    runs = []
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        for i, root in enumerate(order):
            runs.append(run_one(root, configs[str(root)], args.seeds,
                                Path(args.keep or tmp) / f"study{i}", args.extra.split()))  # fmt: skip
    print(f"\nmachine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; {time.strftime('%Y-%m-%d %H:%M %Z')}; config {', '.join(names)}, "
          f"{args.seeds} seeds")  # fmt: skip
    stages = list(runs[0]["timings"])
    pair = len(runs) > 1 and not args.both_orders  # with both orders the ratio is below
    print(f"{'stage':<10}" + "".join(f" {Path(r['root']).name[:18]:>20}" for r in runs)
          + ("   ratio first/last" if pair else ""))  # fmt: skip
    for stage in stages:
        cells = []
        for r in runs:
            u = r["utilisation"].get(stage, {}).get("utilisation")
            cells.append(f"{r['timings'].get(stage, float('nan')):8.1f} s" + (
                f" ({u:4.0%} busy)" if u is not None else " " * 12))  # fmt: skip
        ratio = ""
        if pair and runs[-1]["timings"].get(stage):
            ratio = f"   {runs[0]['timings'].get(stage, float('nan')) / runs[-1]['timings'][stage]:.2f}x"
        print(f"{stage:<10}" + "".join(f" {c:>20}" for c in cells) + ratio)
    print(f"{'total':<10}" + "".join(f" {r['total_s']:8.1f} s{'':12}" for r in runs)
          + (f"   {runs[0]['total_s'] / runs[-1]['total_s']:.2f}x (target >= 5x)" if pair
             else "" if len(runs) > 1
             else f"   target {TARGET_S} s: ratio {runs[0]['total_s'] / TARGET_S:.2f}"))  # fmt: skip
    for r in runs:
        flights = r["flights"]
        sim_s = sum(f.get("sim_s") or 0.0 for f in flights)
        paths = {}
        for f in flights:
            paths[f.get("path", "mavlink")] = paths.get(f.get("path", "mavlink"), 0) + 1
        print(f"{r['root']}: evaluation {len(flights)} flights {paths}, {sim_s:.0f} simulated s, "
              f"{sim_s / r['timings']['eval']:.0f} simulated s per wall s; completed "
              f"{sum(bool(f.get('completed')) for f in flights)}/{len(flights)}")  # fmt: skip
    if args.both_orders and len(roots) > 1:
        means = [mean_run([r for r in runs if r["root"] == str(root)]) for root in roots]
        print("\neach root's mean over its two runs (one in each order):")
        print(f"{'stage':<10}" + "".join(f" {Path(str(r)).name[:18]:>20}" for r in roots)
              + "   ratio first/last")  # fmt: skip
        for stage in [*stages, "total"]:
            vals = [m[stage] for m in means]
            print(f"{stage:<10}" + "".join(f" {v:8.1f} s{'':10}" for v in vals)
                  + f"   {vals[0] / vals[-1]:.2f}x")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps([{k: v for k, v in r.items() if k != "flights"}
                                         for r in runs], indent=2))  # fmt: skip
    return 0


def mean_run(runs: list[dict]) -> dict:
    """Stage and total wall times of one root, averaged over its runs."""
    out = {k: sum(r["timings"].get(k, float("nan")) for r in runs) / len(runs)
           for k in runs[0]["timings"]}  # fmt: skip
    out["total"] = sum(r["total_s"] for r in runs) / len(runs)
    return out


if __name__ == "__main__":
    sys.exit(main())
