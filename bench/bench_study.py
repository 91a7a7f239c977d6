"""Benchmark: wall time of the reliability study on this machine (issue 8).

Runs ``python -m training study`` (default: configs/study/default.yaml, K = 5
demonstration sets x N = 4 seeds x tasks 1-3, every stage from scratch with
``--fresh``) into a temporary folder and prints each stage's wall time, the
total against the 15-minute target (ratio = total / 900 s, <= 1 meets it), the
flights flown and their rate, and which stage dominates.

Usage: python bench/bench_study.py [--config configs/study/default.yaml] [--seeds dev|report]
       [--keep DIR]   (keep the run folder there instead of a temporary one)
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


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--config", default="configs/study/default.yaml")
    ap.add_argument("--seeds", choices=["dev", "report"], default="dev",
                    help="seed range (default dev: a benchmark is not a figure)")  # fmt: skip
    ap.add_argument("--keep", default=None, help="run folder to keep (default: a temporary one)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        run_dir = Path(args.keep or tmp) / "study"
        cmd = [sys.executable, "-m", "training", "study", "--config", args.config, "--seeds", args.seeds,
               "--run-dir", str(run_dir), "--fresh"]  # fmt: skip
        print("$ " + " ".join(cmd), flush=True)
        t0 = time.monotonic()
        res = subprocess.run(cmd, cwd=REPO, stdout=subprocess.DEVNULL)
        total = time.monotonic() - t0
        if res.returncode != 0:
            print(f"study failed with exit code {res.returncode}", file=sys.stderr)
            return 1
        timings = json.loads((run_dir / "timings.json").read_text())
        flights = json.loads((run_dir / "flights.json").read_text())["flights"]
    print(f"\nmachine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; {time.strftime('%Y-%m-%d %H:%M %Z')}")  # fmt: skip
    print(f"{'stage':<10} {'wall s':>8} {'share':>7}")
    for stage, s in timings.items():
        print(f"{stage:<10} {s:8.1f} {s / total:7.1%}")
    print(f"{'total':<10} {total:8.1f}   target {TARGET_S} s: ratio {total / TARGET_S:.2f} "
          f"({'met' if total <= TARGET_S else 'MISSED'})")  # fmt: skip
    sim_s = sum(f.get("sim_s") or 0.0 for f in flights)
    print(f"evaluation: {len(flights)} flights, {sim_s:.0f} simulated s, "
          f"{len(flights) / timings['eval'] * 60:.1f} flights/min, "
          f"{sim_s / timings['eval']:.0f} simulated s per wall s")  # fmt: skip
    print(f"dominant stage: {max(timings, key=timings.get)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
