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
    expert gap   per flight, the policy's sticks (RC_CHANNELS as the vehicle reports them)
                 against the sticks the expert wants on the same frames (its noise-free
                 ``decide``: no reaction delay, hand lag or tremor): mean absolute gap per
                 axis, and the mean elevator of both in steep banks (|roll| > 45 deg) and
                 where the aircraft is more than 200 m below its waypoint, the two places
                 the clone loses altitude

Written to diagnose.json and summarised in STUDY.md.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from common.jsonio import read_json, write_json_atomic
from common.policy_file import load_policy_file
from common.trackfile import load_track
from flightmath.features import ACTION_NAMES, FEATURE_NAMES, N_FEATURES

from . import evaluate, scoring
from .kept import file_sha, key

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


def _trajectory(tlog: str, task: str):
    """(track, per-frame columns) of a flight, rebuilt once from its tlog."""
    track, origin = load_track(evaluate.task_path(task))
    return track, scoring.flight_trajectory(tlog, track, origin)


def flight_ood(tlog: str, task: str, lo: np.ndarray, hi: np.ndarray, flight=None) -> dict:
    """How much of a flight lies outside the training range [lo, hi] of its 12 state
    features (a range of 15 inputs, the previous stick's included, is read for the state's
    12: a stick in [-1, 1] is no new territory); ``flight``: its ``_trajectory`` if already
    read."""
    _track, cols = flight or _trajectory(tlog, task)
    x = cols.get("x")
    if x is None or not len(x):
        return {"frames": 0}
    lo, hi = np.asarray(lo)[:N_FEATURES], np.asarray(hi)[:N_FEATURES]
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


#: |roll| beyond which a frame counts as a steep bank, deg.
STEEP_BANK_DEG = 45.0
#: Height below the current waypoint beyond which a frame counts as low, m.
LOW_M = 200.0


def expert_gap(tlog: str, task: str, aircraft: str = "f16", flight=None) -> dict:
    """The policy's sticks on its own flight against the expert's wanted sticks;
    ``flight``: its ``_trajectory`` if already read."""
    from companion.pilots.expert import ExpertPilot, load_expert_config
    from flightmath.pipeline import Frame

    track, cols = flight or _trajectory(tlog, task)
    x = cols.get("x")
    if x is None or not len(x):
        return {"frames": 0}
    expert = ExpertPilot(load_expert_config(aircraft))
    expert.reset(track, rng=np.random.default_rng(0))
    want = np.array([
        expert.decide(Frame(t_s=float(cols["t_s"][i]), x=x[i],
                            position_enu=cols["position_enu_m"][i],
                            velocity_enu=cols["velocity_enu_m_s"][i],
                            attitude_rad=cols["attitude_rad"][i],
                            euler_rates_rad_s=cols["euler_rates_rad_s"][i],
                            waypoint_k=int(cols["waypoint_k"][i]), passed=None))
        for i in range(len(x))
    ])  # fmt: skip
    got = cols["u"]
    roll_deg = np.degrees(np.abs(cols["attitude_rad"][:, 0]))
    wp_alt = np.array([track.waypoint(int(k))[2] for k in cols["waypoint_k"]])
    masks = {"steep_bank": roll_deg > STEEP_BANK_DEG,
             "low": cols["position_enu_m"][:, 2] < wp_alt - LOW_M}  # fmt: skip
    out = {"frames": len(x),
           "mean_abs_gap": dict(zip(ACTION_NAMES, np.abs(got - want).mean(axis=0).round(4).tolist(),
                                    strict=True))}  # fmt: skip
    for name, m in masks.items():
        out[name] = {"share": round(float(m.mean()), 4),
                     "policy_elevator": round(float(got[m, 1].mean()), 4) if m.any() else None,
                     "expert_elevator": round(float(want[m, 1].mean()), 4) if m.any() else None}  # fmt: skip
    return out


def _set_key(npz, dataset, others, tasks, aircraft, mine) -> str:
    """What one set's diagnosis is made from: its policy, its own and the other sets'
    datasets, the tasks, the aircraft, and each of its flights' tlog (a flight flown again
    is new work even with the same spec)."""
    flights = [[f.get("task"), f.get("seed"), bool(f.get("completed")),
                file_sha(f["tlog"]) if f.get("tlog") else ""] for f in mine]  # fmt: skip
    return key([file_sha(npz), file_sha(dataset), [file_sha(p) for p in others],
                tasks, aircraft, flights])  # fmt: skip


def diagnose(cfg, sd, flights: list[dict], *, fresh: bool = False) -> dict:
    """The study's diagnosis (see module docstring); ``sd`` is the study's ``StudyDir``.
    A set whose inputs (``_set_key``) did not change since the last diagnose.json keeps
    its entry there (every tlog is read again otherwise: minutes per set); ``fresh``
    redoes all."""
    path = sd.root / "diagnose.json"
    before = read_json(path) if path.is_file() and not fresh else {}
    earlier = {(name, s["set"]): s for name, row in before.get("recipes", {}).items()
               for s in row.get("sets", []) if "key" in s}  # fmt: skip
    out: dict = {"axes": list(ACTION_NAMES), "recipes": {}}
    tasks = [t.task for t in cfg.eval_tasks]
    for recipe in cfg.recipes:
        sets = []
        for j in range(cfg.sets):
            npz = sd.policy(recipe, j).with_suffix(".policy.npz")
            if not npz.is_file():
                log.warning("%s set %d: no policy (training failed): not diagnosed", recipe.name, j)
                continue
            aircraft = cfg.aircraft_of(recipe)
            others = [sd.dataset(recipe, k) for k in range(cfg.sets) if k != j]
            mine_all = [f for f in flights if f["recipe"] == recipe.name and f["set"] == j]
            set_key = _set_key(npz, sd.dataset(recipe, j), others, tasks, aircraft, mine_all)
            old = earlier.get((recipe.name, j))
            if old is not None and old["key"] == set_key:
                sets.append(old)
                log.info("%s set %d: diagnosed before from the same inputs: kept", recipe.name, j)
                continue
            net, _ = load_policy_file(npz)
            with np.load(sd.dataset(recipe, j), allow_pickle=False) as z:
                lo, hi = z["x"].min(axis=0), z["x"].max(axis=0)
            per_task = {}
            for t in cfg.eval_tasks:
                mine = [f for f in flights if f["recipe"] == recipe.name and f["set"] == j
                        and f["task"] == t.task]  # fmt: skip
                ood = []
                for f in mine:
                    if not f.get("tlog"):
                        continue
                    fl = _trajectory(f["tlog"], t.task)  # read once for both measures
                    ood.append(dict(flight_ood(f["tlog"], t.task, lo, hi, fl),
                                    completed=f["completed"], seed=f["seed"],
                                    expert_gap=expert_gap(f["tlog"], t.task, aircraft, fl)))  # fmt: skip
                per_task[t.task] = {
                    "completed": sum(f["completed"] for f in mine),
                    "runs": len(mine),
                    "flights": ood,
                    "ood_share_mean": _mean([o.get("ood_share") for o in ood]),
                }
            sets.append({"set": j, "open_loop_mae": open_loop_mae(net, others), "tasks": per_task,
                         "key": set_key})  # fmt: skip
            log.info("diagnosed %s set %d", recipe.name, j)
        out["recipes"][recipe.name] = {"sets": sets}
    write_json_atomic(path, out)
    return out


def most_common(names: list[str]) -> str:
    """The name that occurs most often; a tie goes to the one seen first (never to a set's
    iteration order, which changes with the process's string hashing); "-" for none."""
    return max(names, key=lambda n: (names.count(n), -names.index(n))) if names else "-"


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
                common = most_common(firsts)
                share = d["ood_share_mean"]
                cells.append(
                    f"{d['completed']}/{d['runs']}, {'n/a' if share is None or not math.isfinite(share) else f'{100 * share:.1f} %'}, {common}"
                )
            L.append(f"| {name} | {s['set']} | {mae} | " + " | ".join(cells) + " |")
    L += ["", "The policy's elevator on its own flights against the expert's wanted elevator on "
          f"the same frames (mean stick; steep bank: |roll| > {STEEP_BANK_DEG:g} deg; low: more "
          f"than {LOW_M:g} m below the waypoint), and the share of frames in each:", "",
          "| recipe | set | task | runs completed | steep bank: share, policy / expert | "
          "low: share, policy / expert | mean gap aileron / elevator |",
          "|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, row in diag["recipes"].items():
        for s in row["sets"]:
            for t in tasks:
                d = s["tasks"][t]
                gaps = [
                    f["expert_gap"] for f in d["flights"] if f.get("expert_gap", {}).get("frames")
                ]
                if not gaps:
                    continue
                cells = [_where(gaps, "steep_bank"), _where(gaps, "low")]
                ail = _mean([g["mean_abs_gap"]["aileron"] for g in gaps])
                ele = _mean([g["mean_abs_gap"]["elevator"] for g in gaps])
                L.append(f"| {name} | {s['set']} | {t} | {d['completed']}/{d['runs']} | "
                         + " | ".join(cells) + f" | {ail:.3f} / {ele:.3f} |")  # fmt: skip
    return L


def _where(gaps: list[dict], key: str) -> str:
    share = _mean([g[key]["share"] for g in gaps])
    pol = _mean([g[key]["policy_elevator"] for g in gaps])
    exp = _mean([g[key]["expert_elevator"] for g in gaps])
    if not math.isfinite(pol):
        return f"{100 * share:.1f} %, -"
    return f"{100 * share:.1f} %, {pol:+.3f} / {exp:+.3f}"


def load(sd) -> dict | None:
    p = sd.root / "diagnose.json"
    return read_json(p) if p.is_file() else None
