"""How a policy's elevator answers being high or low, against the labels it learnt from.

Issue 19 (docs/likeness.md, "The altitude the clone does not hold"): the clone holds height
far more loosely than its pilot. This reads a dataset (``training dataset`` or a DAgger
round's ``dataset.npz``) and one or more policy files, keeps the wings-level rows
(|bank| < ``--level-rad``), bins them by their height above the current waypoint, and
prints per bin the mean elevator label beside each policy's mean answer on the same rows,
then the mean elevator in steep banks and each policy's mean absolute error per axis. A
policy whose answers are a fraction of the labels in the outer bins has not learnt to
climb back or descend the way its pilot does.

Usage: python tools/elevator_fit.py DATASET.npz NAME=POLICY.policy.npz [NAME=...]
       [--task task1] [--level-rad 0.15]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common.trackfile import load_track  # noqa: E402
from companion.policies import BCPolicy  # noqa: E402
from training.experiments import evaluate  # noqa: E402

BINS_M = ((-300, -100), (-100, -50), (-50, -20), (-20, 20), (20, 50), (50, 100), (100, 300))


def elevator_table(
    d, answers: dict[str, np.ndarray], waypoint_alt_m: np.ndarray, level_rad: float = 0.15
) -> list[dict]:
    """Rows of the table: per height bin (wings level) and for steep banks, the rows' count,
    the mean elevator label and each policy's mean elevator answer."""
    u = d["u"]
    above_m = d["position_enu_m"][:, 2] - waypoint_alt_m[d["waypoint_k"] % len(waypoint_alt_m)]
    bank = np.abs(d["attitude_rad"][:, 0])
    level = bank < level_rad
    masks = [(f"{lo}..{hi} m", level & (above_m >= lo) & (above_m < hi)) for lo, hi in BINS_M]
    masks.append(("bank > 0.8 rad", bank > 0.8))
    return [{"rows": name, "n": int(m.sum()), "label": float(u[m, 1].mean()),
             **{n: float(a[m, 1].mean()) for n, a in answers.items()}}
            for name, m in masks if m.sum()]  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset", type=Path, help="a dataset .npz (x, u, position_enu_m, ...)")
    ap.add_argument("policies", nargs="+", metavar="NAME=POLICY",
                    help="policy files (.policy.npz) to compare, each named")  # fmt: skip
    ap.add_argument("--task", default="task1", help="the track the dataset was flown on")
    ap.add_argument("--level-rad", type=float, default=0.15, help="wings level: |bank| below this")
    args = ap.parse_args(argv)
    d = dict(np.load(args.dataset, allow_pickle=True))
    track, _ = load_track(evaluate.task_path(args.task))
    answers = {}
    for spec in args.policies:
        name, sep, path = spec.partition("=")
        if not sep:
            ap.error(f"{spec!r}: give NAME=POLICY")
        answers[name] = BCPolicy(path).net(d["x"])
    print(f"{args.dataset}: {len(d['x'])} rows; mean elevator of wings-level rows by height "
          "above the waypoint, and in steep banks")  # fmt: skip
    print(f"{'rows':>16} {'n':>7} {'label':>8} " + " ".join(f"{n:>10}" for n in answers))
    for r in elevator_table(d, answers, track.waypoints_enu[:, 2], args.level_rad):
        print(f"{r['rows']:>16} {r['n']:7d} {r['label']:+8.4f} "
              + " ".join(f"{r[n]:+10.4f}" for n in answers))  # fmt: skip
    for n, a in answers.items():
        print(f"{n}: mean |label - answer| per axis (aileron, elevator, rudder) "
              f"{np.round(np.abs(d['u'] - a).mean(axis=0), 4).tolist()}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
