"""Why a cloned policy fails: open-loop error against closed-loop outcome, and where
its flights leave the training distribution (the study's ``diagnose`` stage).

Per recipe and demonstration set:

    open loop    mean absolute error per axis (aileron, elevator, rudder) of the set's
                 policy on the *other* sets' demonstrations (raw rows, RC labels):
                 independent data from the same expert, so a low error means the
                 policy learned the pilot, not its own set
    closed loop  per task: runs completed, and per flight the share of frames whose
                 state lies outside the range of the set's training data (any feature,
                 and per feature), the feature that left it first, and the share of
                 frames with the distance input beyond 1 (task 3's legs grow to 2.4 d)

Written to diagnose.json and summarised in STUDY.md.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from common.jsonio import read_json, write_json_atomic
from common.policy_file import load_policy_file
from common.trackfile import load_track
from flightmath.features import ACTION_NAMES, FEATURE_NAMES

from . import evaluate

log = logging.getLogger("training.experiments.diagnose")


def _raw_rows(path) -> tuple[np.ndarray, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        keep = ~z["mirrored"]
        return z["x"][keep], z["u"][keep]


def open_loop_mae(net, datasets: list) -> list[float]:
    """MAE per axis of ``net`` on the raw rows of ``datasets`` (NaN when there are none)."""
    xs, us = zip(*[_raw_rows(p) for p in datasets], strict=True) if datasets else ((), ())
    if not xs:
        return [math.nan] * 3
    x, u = np.concatenate(xs), np.concatenate(us)
    return np.abs(net(x) - u).mean(axis=0).tolist()


def flight_ood(tlog: str, task: str, lo: np.ndarray, hi: np.ndarray) -> dict:
    """How much of a flight lies outside the training range [lo, hi] (per feature)."""
    track, origin = load_track(evaluate.task_path(task))
    x = evaluate.flight_trajectory(tlog, track, origin).get("x")
    if x is None or not len(x):
        return {"frames": 0}
    out = (x < lo) | (x > hi)
    any_out = out.any(axis=1)
    first = int(np.argmax(any_out)) if any_out.any() else None
    return {
        "frames": len(x),
        "ood_share": float(any_out.mean()),
        "ood_share_per_feature": dict(
            zip(FEATURE_NAMES, out.mean(axis=0).round(4).tolist(), strict=True)
        ),
        "first_ood_feature": None if first is None else FEATURE_NAMES[int(np.argmax(out[first]))],
        "first_ood_t_s": None if first is None else round(first * 0.1, 1),
        "dist_over_1_share": float((x[:, 11] > 1.0).mean()),
        "max_dist_i_n": float(x[:, 11].max()),
    }


def diagnose(cfg, sd, flights: list[dict]) -> dict:
    """The study's diagnosis (see module docstring); ``sd`` is the study's ``StudyDir``."""
    out: dict = {"axes": list(ACTION_NAMES), "recipes": {}}
    for recipe in cfg.recipes:
        sets = []
        for j in range(cfg.sets):
            npz = sd.policy(recipe, j).with_suffix(".policy.npz")
            if not npz.is_file():
                log.warning("%s set %d: no policy (training failed): not diagnosed", recipe.name, j)
                continue
            net, _ = load_policy_file(npz)
            others = [sd.dataset(recipe, k) for k in range(cfg.sets) if k != j]
            with np.load(sd.dataset(recipe, j), allow_pickle=False) as z:
                lo, hi = z["x"].min(axis=0), z["x"].max(axis=0)
            per_task = {}
            for t in cfg.eval_tasks:
                mine = [f for f in flights if f["recipe"] == recipe.name and f["set"] == j
                        and f["task"] == t.task]  # fmt: skip
                ood = [dict(flight_ood(f["tlog"], t.task, lo, hi), completed=f["completed"], seed=f["seed"])
                       for f in mine if f.get("tlog")]  # fmt: skip
                per_task[t.task] = {
                    "completed": sum(f["completed"] for f in mine),
                    "runs": len(mine),
                    "flights": ood,
                    "ood_share_mean": _mean([o.get("ood_share") for o in ood]),
                }
            sets.append({"set": j, "open_loop_mae": open_loop_mae(net, others), "tasks": per_task})
            log.info("diagnosed %s set %d", recipe.name, j)
        out["recipes"][recipe.name] = {"sets": sets}
    write_json_atomic(sd.root / "diagnose.json", out)
    return out


def _mean(values) -> float:
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    return float(np.mean(v)) if v else math.nan


def markdown(diag: dict, tasks: list[str]) -> list[str]:
    """Per recipe and set: open-loop MAE per axis beside completion and out-of-range share."""
    L = ["## Diagnosis: open-loop error against closed-loop outcome", "",
         "Open-loop MAE per axis on the *other* sets' demonstrations (independent data from the "
         "same expert); per task: runs completed, mean share of flight frames outside the "
         "training range, and the feature that left it first most often.", "",
         "| recipe | set | MAE aileron / elevator / rudder | "
         + " | ".join(f"{t}: completed, out-of-range share, first feature" for t in tasks) + " |",
         "|---|---|---|" + "---|" * len(tasks)]  # fmt: skip
    for name, row in diag["recipes"].items():
        for s in row["sets"]:
            mae = " / ".join("n/a" if v is None else f"{v:.3f}" for v in s["open_loop_mae"])
            cells = []
            for t in tasks:
                d = s["tasks"][t]
                firsts = [
                    f.get("first_ood_feature") for f in d["flights"] if f.get("first_ood_feature")
                ]
                common = max(set(firsts), key=firsts.count) if firsts else "-"
                share = d["ood_share_mean"]
                cells.append(
                    f"{d['completed']}/{d['runs']}, {'n/a' if share is None or not math.isfinite(share) else f'{100 * share:.1f} %'}, {common}"
                )
            L.append(f"| {name} | {s['set']} | {mae} | " + " | ".join(cells) + " |")
    return L


def load(sd) -> dict | None:
    p = sd.root / "diagnose.json"
    return read_json(p) if p.is_file() else None
