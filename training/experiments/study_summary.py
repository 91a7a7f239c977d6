"""The study's summary: statistics per recipe and task, and STUDY.md (``study.py``'s
summary stage; the tables themselves are ``study_tables``)."""

from __future__ import annotations

import math

import numpy as np

from common.config import to_dict

from . import fidelity, scoring
from .pathcheck import paths_line, paths_summary
from .stats import bootstrap_mean_interval, iqm, wilson_interval
from .study_config import StudyConfig, task_label
from .study_tables import markdown_table, per_set_tables


def failure_kind(run: dict) -> str:
    """A short class of why a run did not complete (for counting)."""
    text = (run.get("failure") or run.get("exit_reason") or "").lower()
    if run.get("completed"):
        return "completed"
    for word, kind in (
        ("missed", "missed waypoints"),
        ("altitude band", "left the altitude band"),
        ("max-sim-s", "time limit"),
        ("time limit", "time limit"),
        ("rollout error", "rollout error"),
        ("no policy", "training failed"),
        ("wall-clock", "wall-clock timeout"),
        ("link lost", "link lost"),
    ):
        if word in text:
            return kind
    if "crash" in text or "emergency" in text or "ground" in text or "envelope" in text:
        return "crash"
    return "other"


def summarise_task(flights: list[dict], sets: int, *, seed: int) -> dict:
    """Statistics of one recipe on one task (see module docstring)."""
    per_set = []
    for j in range(sets):
        mine = [f for f in flights if f["set"] == j]
        done = [f for f in mine if f["completed"]]
        d_done = [float(f["d_bar_m"]) for f in done]
        per_set.append({
            "set": j,
            "runs": len(mine),
            "completed": len(done),
            "d_bar_completed_m": float(np.mean(d_done)) if d_done else math.nan,
            "d_tau_completed_m": _mean([f.get("d_tau_m") for f in done]),
            "waypoints_passed": sum(f["waypoints_passed"] for f in mine),
            "waypoints_reached": sum(scoring.count_reached(f["passing_distances_m"]) for f in mine),
        })  # fmt: skip
    n_runs = len(flights)
    n_done = sum(f["completed"] for f in flights)
    set_means = [s["d_bar_completed_m"] for s in per_set]
    done_d = [float(f["d_bar_m"]) for f in flights if f["completed"]]
    kinds: dict[str, int] = {}
    for f in flights:
        if not f["completed"]:
            kinds[failure_kind(f)] = kinds.get(failure_kind(f), 0) + 1
    return {
        "runs": n_runs,
        "completed": n_done,
        "completion": n_done / n_runs if n_runs else math.nan,
        "completion_ci95": wilson_interval(n_done, n_runs),
        "sets_with_a_completed_run": sum(s["completed"] > 0 for s in per_set),
        "sets_all_completed": sum(s["completed"] == s["runs"] > 0 for s in per_set),
        "d_bar_completed_m": _mean(set_means),
        "d_bar_completed_ci95_m": bootstrap_mean_interval(set_means, seed=seed),
        "d_bar_completed_pooled_m": _mean(done_d),
        "d_bar_completed_iqm_m": iqm(done_d),
        "d_tau_completed_m": _mean([s["d_tau_completed_m"] for s in per_set]),
        "failure_kinds": kinds,
        "failures": [
            {"set": f["set"], "seed": f["seed"], "reason": f.get("failure", f["exit_reason"])}
            for f in flights
            if not f["completed"]
        ],
        "per_set": per_set,
    }


def _mean(values) -> float:
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    return float(np.mean(v)) if v else math.nan


def summarise(cfg: StudyConfig, flights: list[dict], demos: dict[str, list[dict]]) -> dict:
    rows = {}
    for recipe in cfg.recipes:
        tasks = {}
        for t in cfg.eval_tasks:
            mine = [f for f in flights if f["recipe"] == recipe.name and f["task"] == t.task]
            tasks[t.task] = summarise_task(mine, cfg.sets, seed=cfg.range.eval)
        exp = demos[recipe.name]
        rows[recipe.name] = {
            "recipe": to_dict(recipe),
            "tasks": tasks,
            "expert_d_bar_m": _mean([d["aggregate"]["d_bar_m"] for d in exp]),
            "expert_flights_completed": sum(d["aggregate"]["completed_runs"] for d in exp),
            "expert_flights": sum(d["aggregate"]["runs"] for d in exp),
        }
    return {
        "seed_range": cfg.seed_range,
        "seeds": to_dict(cfg.range),
        "sets": cfg.sets,
        "runs_per_task": cfg.runs_per_task,
        "demo": {
            "task": cfg.demo_task,
            "flights": cfg.demo_flights,
            "laps_per_flight": cfg.demo_laps_per_flight,
            "aircraft": cfg.aircraft,
        },  # fmt: skip
        "eval_seeds": cfg.eval_seeds(),
        "demo_seeds": {
            j: [cfg.demo_seed0(j) + f for f in range(cfg.demo_flights)] for j in range(cfg.sets)
        },  # fmt: skip
        "demo_seeds_by_recipe": {
            r.name: {
                j: [cfg.demo_seed0(j) + f for f in range(cfg.flights_of(r))]
                for j in range(cfg.sets)
            }
            for r in cfg.recipes
        },  # fmt: skip
        "train_seeds": [cfg.train_seed(j) for j in range(cfg.sets)],
        "tasks": [to_dict(t) for t in cfg.eval_tasks],
        "recipes": rows,
        "interval_method": "completion: Wilson score 95 %; d-bar: mean over sets of each "
        "set's mean over its completed runs, percentile bootstrap 95 % over sets",
        "flight_paths": paths_summary(flights),
    }


def diagnosis_lines(sd, result: dict) -> list[str]:
    from . import diagnose

    diag = diagnose.load(sd)
    if diag is None:
        return []
    return [*diagnose.markdown(diag, [t["task"] for t in result["tasks"]]), ""]


def write_markdown(sd, result: dict, command: str):
    from common.atomic import atomic_write

    L = [
        "# Reliability study",
        "",
        f"{result['sets']} independent demonstration sets x {result['runs_per_task']} evaluation "
        f"seeds per task, **{result['seed_range']}** seeds (demonstrations {result['seeds']['demo']}+, "
        f"training {result['seeds']['train']}+, evaluation {result['eval_seeds']}). "
        f"Intervals: {result['interval_method']}.",
        "",
        f"Repeat: `{command}`",
        "",
        paths_line(result.get("flight_paths")),
        "",
        *fidelity.headline(result),
        *markdown_table(result),
        *per_set_tables(result),
        "",
        *fidelity.markdown(
            result.get("likeness") or {}, {t["task"]: task_label(t) for t in result["tasks"]}
        ),  # fmt: skip
        *diagnosis_lines(sd, result),
        "![study](study.png)",
        "",
    ]
    with atomic_write(sd.markdown, "w") as fh:
        fh.write("\n".join(L))
    return sd.markdown
