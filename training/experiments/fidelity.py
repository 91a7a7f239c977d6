"""Does the clone fly like its pilot? The study's expert row and its "flies like its pilot" section.

The expert as a row. ``expert_items`` turns the study's evaluation flights into the
expert's: for every distinct (aircraft, task, seed) a clone flies, the synthetic expert
flies the same spec (same track, length, seed, bridge config, hence the same seeded start)
with ``--pilot expert``. They are flown by the study's eval stage (``fly_expert``, kept in
``expert_flights.json`` like every other flight), so every clone figure stands beside the
pilot's on identical conditions.

The figures (``summarise``, per recipe and task, over completed flights only):

- **d-bar against d-bar**: each completed clone run's d-bar (eq. 12) beside the expert's
  runs on the same seeds.
- **d-bar tau\\***: eq. 13 of each clone flight against the expert's flight of the same task
  and seed (the issue's figure), and against the union of the expert's flights of the
  *other* seeds; beside them the expert's own run-to-run baseline, each expert flight
  against the union of its other seeds' flights (the paper's lap-vs-laps,
  ``leave_one_out_deviation``). The ratio (``d_tau_ratio``) is the like-for-like one: the
  clone's flight of seed s and the expert's flight of seed s each measured against the same
  reference, the expert's flights of every seed but s. The same-seed figure over that
  baseline (``d_tau_ratio_same_seed``, this section's ratio until FIGURES_VERSION 3) is not
  like for like: its reference is one flight, the baseline's N - 1, and the nearest of more
  flights is nearer (on the expert itself, one other flight gives about twice the union's
  figure: docs/training.md, "Flies like its pilot").
- **behaviour** (``flightmath.behaviour``): reaction time, roll overshoot, bank and radius
  in the turns, pooled over the flights' events; share of frames with ||u|| > 0.6; aileron
  roughness; altitude spread; per-axis stick W1 against the expert's sticks on the same task.
- **discriminator** (``likeness.discriminate``): AUC of expert against clone windows, folds
  dealt by (task, seed), with its bootstrap interval over flights; and the cues, the window
  features that tell them apart best one at a time (``likeness.feature_cues``).

The figures are kept in ``likeness.json`` (keyed by every flight's key) with one PNG per
recipe, ``likeness_<recipe>.png`` (tracks overlaid per task, stick histograms).
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from common.errors import BcpilotError
from common.jsonio import read_json
from common.trackfile import load_track
from flightmath import behaviour as bh
from flightmath.metrics import leave_one_out_deviation, trajectory_deviation

from . import evaluate, likeness, scoring
from .kept import fly_kept, is_kept, keep, key

log = logging.getLogger("training.experiments.fidelity")
#: The project's default recipe (docs/training.md, "The bcpilot recipe"): the report leads with it.
DEFAULT_RECIPE = "bcpilot"
#: Behaviour metrics pooled over a flight set's events, with their units (table order).
EVENT_METRICS = {"reaction_s": "s", "roll_overshoot_deg": "deg", "turn_bank_deg": "deg",
                 "turn_radius_m": "m"}  # fmt: skip
EXPERT = "expert"
#: Part of ``likeness.json``'s key: raise it when a figure's definition changes, so a kept
#: file made by the old definitions is made again.
FIGURES_VERSION = 4


# ---------------------------------------------------------------------------
# The expert row: the same flights, flown by the expert
# ---------------------------------------------------------------------------


def expert_items(items: list, root: Path) -> list[tuple[dict, object, None]]:
    """The expert's flights for the study's ``(where, spec, expert)`` items: one per distinct
    (aircraft, task, seed), the clone's spec with ``pilot="expert"`` and its own folder."""
    out, seen = [], set()
    for where, spec, _ in items:
        k = (spec.aircraft, where["task"], spec.seed)
        if k in seen:
            continue
        seen.add(k)
        folder = root / EXPERT / spec.aircraft / where["task"]
        out.append(({"recipe": EXPERT, "set": None, "task": where["task"], "aircraft": spec.aircraft},
                    replace(spec, pilot=EXPERT, out_dir=str(folder)), None))  # fmt: skip
    return out


def expert_store(root: Path) -> Path:
    return root / "expert_flights.json"


def fly_expert(cfg, sd, items: list, *, fresh: bool | None = None) -> list[dict]:
    """Fly (or keep) the expert on the study's evaluation flights (``expert_items``);
    ``fresh`` None follows the run's ``--fresh``."""
    return fly_kept(expert_items(items, sd.root), expert_store(sd.root),
                    fresh=sd.fresh if fresh is None else fresh, workers=cfg.workers,
                    desc="expert on the study flights", executor=cfg.executor)  # fmt: skip


# ---------------------------------------------------------------------------
# What each flight's tlog says
# ---------------------------------------------------------------------------


def read_flight(flight: dict) -> dict | None:
    """Columns, behaviour and windows of one completed flight (None: nothing to read)."""
    if not flight.get("completed") or not flight.get("tlog"):
        return None
    track, origin = load_track(evaluate.task_path(flight["task"]))
    try:
        cols = scoring.flight_trajectory(flight["tlog"], track, origin)
    except (BcpilotError, OSError) as exc:
        log.warning("%s: unreadable (%s): left out of the likeness figures", flight["tlog"], exc)
        return None
    return from_columns(flight, cols) if len(cols["t_s"]) >= 2 else None


def from_columns(flight: dict, cols: dict) -> dict:
    """What the section uses of one flight: its record, positions (N, 3) m, sticks (N, 3),
    behaviour (``flightmath.behaviour.flight_behaviour``) and window features."""
    return {"flight": flight, "pos": cols["position_enu_m"], "u": cols["u"],
            "behaviour": bh.flight_behaviour(cols), "windows": likeness.window_features(cols)}  # fmt: skip


def _stats(values) -> dict:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if not v.size:
        return {"n": 0, "median": math.nan, "iqr": [math.nan, math.nan]}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"n": int(v.size), "median": float(med), "iqr": [float(q1), float(q3)]}


def _behaviour(reads: list[dict]) -> dict:
    out = {m: _stats([x for r in reads for x in r["behaviour"][m]]) for m in EVENT_METRICS}
    out["large_stick_share"] = _stats([r["behaviour"]["large_stick_share"] for r in reads])
    out["aileron_roughness"] = _stats([r["behaviour"]["roughness"][0] for r in reads])
    out["altitude_spread_m"] = _stats([r["behaviour"]["altitude_spread_m"] for r in reads])
    return out


def _mean(v) -> float:
    v = [x for x in v if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


def task_figures(clone: list[dict], expert: list[dict], *, seed: int) -> dict:
    """The section's figures for one recipe on one task from its read flights."""
    by_seed = {r["flight"]["seed"]: r for r in expert}
    paired = [trajectory_deviation(r["pos"], by_seed[r["flight"]["seed"]]["pos"])
              for r in clone if r["flight"]["seed"] in by_seed]  # fmt: skip
    loo = leave_one_out_deviation([r["pos"] for r in expert]) if len(expert) > 1 else []
    others = [trajectory_deviation(r["pos"], np.vstack(ref))
              for r in clone if (ref := [e["pos"] for e in expert if e["flight"]["seed"] != r["flight"]["seed"]])]  # fmt: skip
    # The expert's flights against one other seed's flight each (the same-seed figure's one
    # reference flight): shows how far a single reference inflates eq. 13 (docs/training.md).
    one = [trajectory_deviation(a["pos"], b["pos"]) for a in expert for b in expert
           if a["flight"]["seed"] != b["flight"]["seed"]]  # fmt: skip
    d_ce, d_ee, d_co = _mean(paired), _mean(list(loo)), _mean(others)
    d_c = _mean([r["flight"]["d_bar_m"] for r in clone])
    d_e = _mean([r["flight"]["d_bar_m"] for r in expert])
    both = clone + expert
    disc = likeness.discriminate([r["windows"] for r in both],
                                 [0] * len(clone) + [1] * len(expert),
                                 groups=[r["flight"]["seed"] for r in both], seed=seed)  # fmt: skip
    u_e = np.concatenate([r["u"] for r in expert]) if expert else np.zeros((0, 3))
    u_c = np.concatenate([r["u"] for r in clone]) if clone else np.zeros((0, 3))
    return {
        "flights": {"clone": len(clone), "expert": len(expert)},
        "clone_d_bar_m": [float(r["flight"]["d_bar_m"]) for r in clone],
        "expert_d_bar_m": [float(r["flight"]["d_bar_m"]) for r in expert],
        "d_bar_ratio": d_c / d_e if d_e > 0 else math.nan,
        "d_tau_clone_expert_m": d_ce,
        "d_tau_expert_expert_m": d_ee,
        "d_tau_expert_one_other_m": _mean(one),
        "d_tau_clone_expert_others_m": d_co,
        "d_tau_ratio": d_co / d_ee if d_ee > 0 else math.nan,
        "d_tau_ratio_same_seed": d_ce / d_ee if d_ee > 0 else math.nan,
        "clone": _behaviour(clone),
        "expert": _behaviour(expert),
        "stick_w1": bh.stick_wasserstein(u_c, u_e).tolist() if len(u_c) and len(u_e) else [math.nan] * 3,
        "discriminator": disc,
        "cues": likeness.feature_cues(
            np.vstack([r["windows"] for r in clone]) if clone else np.zeros((0, 60)),
            np.vstack([r["windows"] for r in expert]) if expert else np.zeros((0, 60)),
        ),
    }  # fmt: skip


def summarise(cfg, sd, flights: list[dict], experts: list[dict] | None, plot: bool = True) -> dict:
    """Every recipe's "flies like its pilot" figures (module docstring) from the clone's
    ``flights`` and the expert row's ``experts`` on the same flights (None: no row), kept in
    ``likeness.json`` while its flights are the same; PNGs ``likeness_<recipe>.png``."""
    if not cfg.expert_row or experts is None:
        return {}
    mark = sd.root / "likeness.json"
    work = key([[f.get("key") for f in flights], [f.get("key") for f in experts],
                [r.name for r in cfg.recipes], FIGURES_VERSION])  # fmt: skip
    pngs = [sd.root / f"likeness_{r.name}.png" for r in cfg.recipes] if plot else []
    if is_kept(mark, work, pngs, fresh=sd.fresh):
        log.info("%s: made from the same flights: kept", mark)
        return read_json(mark)["likeness"]
    tasks = [t.task for t in cfg.eval_tasks]
    exp_reads = {t: [r for f in experts if f["task"] == t and (r := read_flight(f))] for t in tasks}
    out: dict = {"recipes": {}, "expert_flights": len(experts), "default_recipe": DEFAULT_RECIPE}
    for n, recipe in enumerate(cfg.recipes):
        rows, pairs = {}, {}
        aircraft = cfg.aircraft_of(recipe)
        for t in tasks:
            mine = [f for f in flights if f["recipe"] == recipe.name and f["task"] == t]
            clone = [r for f in mine if (r := read_flight(f))]
            ex = [r for r in exp_reads[t] if r["flight"].get("aircraft", aircraft) == aircraft]
            rows[t] = {**task_figures(clone, ex, seed=cfg.range.eval + n), "runs": len(mine)}
            pairs[t] = (clone, ex)
        out["recipes"][recipe.name] = {"tasks": rows, "all_tasks": _pooled_auc(pairs, cfg)}
        if plot:
            from . import plots  # matplotlib only when plotting

            plots.likeness_plot(sd.root / f"likeness_{recipe.name}.png", recipe.name,
                                {t: (load_track(evaluate.task_path(t))[0], *pairs[t]) for t in tasks})  # fmt: skip
    keep(mark, work, likeness=out)
    return out


def _pooled_auc(pairs: dict, cfg) -> dict:
    """The discriminator over every task at once (folds dealt by task and seed)."""
    both = [(r, 0) for c, _ in pairs.values() for r in c]
    both += [(r, 1) for _, e in pairs.values() for r in e]
    return likeness.discriminate([r["windows"] for r, _ in both], [c for _, c in both],
                                 groups=[(r["flight"]["task"], r["flight"]["seed"]) for r, _ in both],
                                 seed=cfg.range.eval)  # fmt: skip


# ---------------------------------------------------------------------------
# Markdown
# ---------------------------------------------------------------------------


def _n(v, nd: int = 0) -> str:
    return f"{v:.{nd}f}" if v is not None and math.isfinite(v) else "n/a"


def _range(v: list, nd: int = 0) -> str:
    v = [x for x in v if x is not None and math.isfinite(x)]
    if not v:
        return "n/a"
    return _n(v[0], nd) if len(v) == 1 else f"{_n(min(v), nd)}–{_n(max(v), nd)}"


def _auc(d: dict) -> str:
    lo, hi = d.get("auc_ci95", [None, None])
    return f"{_n(d.get('auc'), 2)} ({_n(lo, 2)}–{_n(hi, 2)})"


def _med(s: dict, nd: int) -> str:
    return (
        f"{_n(s['median'], nd)} [{_n(s['iqr'][0], nd)}–{_n(s['iqr'][1], nd)}]" if s["n"] else "n/a"
    )


def markdown(lk: dict, task_labels: dict[str, str]) -> list[str]:
    """The "flies like its pilot" section: two tables (figures, behaviour)."""
    if not lk or not lk.get("recipes"):
        return []
    L = ["## Flies like its pilot (issue 19)", "",
         "The expert flew the study's evaluation flights itself (same tasks, seeds and starts: "
         f"{lk['expert_flights']} flights). Completed flights only; clone d̄ and expert d̄ per run "
         "(range over runs) and the ratio of their means; d̄τ* (eq. 13) of each clone flight against the expert's flight of the "
         "same task and seed, and against the expert's flights of the other seeds, beside the expert's run-to-run d̄τ* (each expert flight against its "
         "other seeds' flights); the d̄τ* ratio is other seeds over run-to-run, both measured against the same flights "
         "(the same-seed figure over run-to-run in brackets: one reference flight against N - 1, not like for like); AUC of a flight-split discriminator on 10-s windows (0.5: cannot be "
         "told apart), 95 % bootstrap interval over flights. Definitions: docs/training.md, "
         "\"Flies like its pilot\".", "",
         "| recipe | task | flights clone / expert | clone d̄ | expert d̄ | d̄ ratio | d̄τ* clone → expert, same seed | "
         "d̄τ* clone → expert, other seeds | d̄τ* expert → expert | d̄τ* ratio (same seed) | AUC (95 % CI) |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, row in lk["recipes"].items():
        for t, s in row["tasks"].items():
            L.append(f"| {name} | {task_labels.get(t, t)} | {s['flights']['clone']}/{s['runs']} / "
                     f"{s['flights']['expert']} | {_range(s['clone_d_bar_m'])} m | "
                     f"{_range(s['expert_d_bar_m'])} m | {_n(s.get('d_bar_ratio'), 2)} | "
                     f"{_n(s['d_tau_clone_expert_m'])} m | {_n(s.get('d_tau_clone_expert_others_m'))} m | "
                     f"{_n(s['d_tau_expert_expert_m'])} m | {_n(s['d_tau_ratio'], 2)} "
                     f"({_n(s.get('d_tau_ratio_same_seed'), 2)}) | {_auc(s['discriminator'])} |")  # fmt: skip
        L.append(f"| {name} | all tasks | | | | | | | | | {_auc(row['all_tasks'])} |")
    L += ["", "Behaviour (median [interquartile range] over the flights' events; `flightmath.behaviour`): "
          "reaction time from a waypoint switch to the first deliberate stick response, roll overshoot "
          "(peak bank minus settled bank in a turn), settled bank and radius of the turns, share of "
          "frames with ‖u‖ > 0.6, mean |Δu| of the aileron per frame and the altitude's standard deviation (per flight), and per-axis "
          "stick Wasserstein-1 against the expert's sticks on the same task.", "",
          "| pilot | task | reaction s | roll overshoot deg | bank in turns deg | turn radius m | "
          "‖u‖ > 0.6 | aileron \\|Δu\\| | altitude spread m | stick W1 ail / ele / rud |", "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    first = next(iter(lk["recipes"].values()))["tasks"]
    rows = [(EXPERT, t, s["expert"], None) for t, s in first.items()]
    rows += [(name, t, s["clone"], s["stick_w1"]) for name, row in lk["recipes"].items()
             for t, s in row["tasks"].items()]  # fmt: skip
    for who, t, b, w1 in rows:
        w = " / ".join(_n(x, 3) for x in w1) if w1 else "—"
        L.append(f"| {who} | {task_labels.get(t, t)} | {_med(b['reaction_s'], 1)} | "
                 f"{_med(b['roll_overshoot_deg'], 1)} | {_med(b['turn_bank_deg'], 0)} | "
                 f"{_med(b['turn_radius_m'], 0)} | {_med(b['large_stick_share'], 2)} | "
                 f"{_med(b['aileron_roughness'], 3)} | {_med(b.get('altitude_spread_m', _stats([])), 0)} | {w} |")  # fmt: skip
    L += ["", "What still tells them apart, one window feature at a time (`likeness.feature_cues`): the "
          "three features whose AUC, expert against clone windows, is furthest from 0.5 (below 0.5: "
          "larger in the clone's windows; mad: mean |frame-to-frame change|).", "",
          "| recipe | task | cues (AUC) |", "|---|---|---|"]  # fmt: skip
    for name, row in lk["recipes"].items():
        for t, s in row["tasks"].items():
            cues = (
                ", ".join(f"{c['feature']} {_n(c['auc'], 2)}" for c in s.get("cues", [])) or "n/a"
            )
            L.append(f"| {name} | {task_labels.get(t, t)} | {cues} |")
    L += [""] + [f"![flies like its pilot: {name}](likeness_{name}.png)" for name in lk["recipes"]]
    return L + [""]


def headline(result: dict) -> list[str]:
    """One paragraph that leads the report: the default recipe's completion per task and its
    likeness figures (or the first recipe's where the study has no default)."""
    recipes = result.get("recipes") or {}
    if not recipes:
        return []
    name = DEFAULT_RECIPE if DEFAULT_RECIPE in recipes else next(iter(recipes))
    row = recipes[name]
    parts = []
    for t in result["tasks"]:
        s = row["tasks"][t["task"]]
        parts.append(f"{t['task']} {s['completed']}/{s['runs']}")
    lk = (result.get("likeness") or {}).get("recipes", {}).get(name)
    like = ""
    if lk:
        ratios = ", ".join(f"{t} {_n(s['d_tau_ratio'], 2)}" for t, s in lk["tasks"].items())
        aucs = ", ".join(
            f"{t} {_n(s['discriminator'].get('auc'), 2)}" for t, s in lk["tasks"].items()
        )
        like = (f" Does it fly like its pilot? d̄τ* to the expert's flights over the expert's own "
                f"run-to-run d̄τ*, against the same flights (1 = as close as the expert to "
                f"itself): {ratios}; a discriminator tells "
                f"clone from expert windows at AUC {aucs} (all tasks {_auc(lk['all_tasks'])}; "
                "0.5 = indistinguishable). The goals of issue 19 (ratio ≤ 1.5, AUC ≤ 0.65) are "
                "judged on the report seeds only.")  # fmt: skip
    return [f"**The default recipe, `{name}`** ({result['seed_range']} seeds, {result['sets']} sets "
            f"x {result['runs_per_task']} seeds): runs completed {', '.join(parts)}.{like}", ""]  # fmt: skip
