"""``python -m training eval MODEL --task TASK``: fly a policy over MAVLink, score it.

Each run is a real bridge + companion pair in lockstep (``rollout.fly_episode``),
seeded: runs differ by seed (initial-condition jitter and, when the bridge
config enables it, sensor noise); the same seed reproduces a run exactly.
Runs go to a pool of worker processes (default: one per core), each flight
with its own bridge and port, behind one progress bar.

Per run: waypoints passed, laps, d-bar (eq. 12), d-bar tau* (eq. 13) against
the expert's trajectory when one is given, the altitude band, and whether and
why the flight failed. Over runs: d-bar over all passes with a bootstrap 1-sigma.
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from common.errors import BcpilotError
from common.jsonio import write_json_atomic
from common.tasks import EVAL_BRIDGE_CONFIG, TASKS
from common.trackfile import load_track

from .executors import (
    ExecutorConfig,
    FlightScoring,
    add_executor_arguments,
    check_paths,
    executor_from_args,
    make_executor,
)
from .rollout import EpisodeSpec, RolloutError, fly_episode
from .scoring import (
    aggregate,
    print_table,
    score_run,
)

log = logging.getLogger("training.eval")


def task_path(task: str) -> str:
    """A task name (task1..3) or a track file path."""
    if task in TASKS:
        return TASKS[task]
    if Path(task).is_file():
        return task
    raise BcpilotError(f"unknown task {task!r}: use one of {sorted(TASKS)} or a track file")


def pilot_arg(model: str) -> str:
    """Companion --pilot for a model argument: expert, neutral, a .npz or a .pt checkpoint."""
    if model in ("expert", "neutral") or model.startswith("bc:"):
        return model
    p = Path(model)
    if p.suffix == ".pt":
        p = p.with_suffix(".policy.npz")
    if not p.is_file():
        raise BcpilotError(f"{model}: no policy file {p} (export the checkpoint first)")
    return f"bc:{p}"


# ---------------------------------------------------------------------------
# Running many flights
# ---------------------------------------------------------------------------


def fly_and_score(spec: EpisodeSpec, expert_xyz_m: np.ndarray | None) -> dict:
    """Fly one spec here and score it."""
    try:
        record = fly_episode(spec)
    except RolloutError as exc:
        return failed_flight(spec, "rollout error", str(exc))
    return score_record(record, expert_xyz_m)


def score_record(record: dict, expert_xyz_m: np.ndarray | None) -> dict:
    """score_run for a rollout record, with its own track."""
    track, origin = load_track(record["spec"]["track"])
    return score_run(record, track, expert_xyz_m, origin)


def failed_flight(spec: EpisodeSpec, reason: str, failure: str) -> dict:
    """The result of a flight that could not be flown at all (a result, not a crash)."""
    return {
        "name": spec.name, "seed": spec.seed, "exit_code": -2, "exit_reason": reason,
        "completed": False, "failure": failure, "waypoints_passed": 0, "laps": 0,
        "passing_distances_m": [], "d_bar_m": float("nan"), "wall_s": 0.0, "tlog": "",
    }  # fmt: skip


#: What the executors call to score the flights they run (they never import this module).
SCORING = FlightScoring(fly_and_score, score_record, failed_flight)


def run_many(
    specs: Sequence[EpisodeSpec],
    *,
    expert_xyz_m: np.ndarray | Sequence[np.ndarray | None] | None = None,
    workers: int | None = None,
    desc: str = "flights",
    progress: bool = True,
    on_result: Callable[[int, dict], None] | None = None,
    executor: ExecutorConfig | None = None,
) -> list[dict]:
    """Fly every spec with ``executor`` (default: a process pool here, ``workers``
    processes); results in spec order. ``expert_xyz_m``: one expert trajectory for all
    specs, or a list with one (or None) per spec."""
    if expert_xyz_m is None or isinstance(expert_xyz_m, np.ndarray):
        experts = [expert_xyz_m] * len(specs)
    else:
        experts = list(expert_xyz_m)
        if len(experts) != len(specs):
            raise ValueError(f"{len(experts)} expert trajectories for {len(specs)} specs")
    if not specs:
        return []
    ex = make_executor(executor, workers=workers)
    results = ex.flights(specs, experts, scoring=SCORING, desc=desc, progress=progress,
                         on_result=on_result)  # fmt: skip
    check_paths(results, desc)  # in process: the sample re-flown over MAVLink must agree
    return results


def evaluation_specs(
    *,
    pilot: str,
    task: str,
    out_dir: str | Path,
    runs: int,
    seed0: int,
    aircraft: str = "f16",
    laps: int | None = None,
    waypoints: int | None = None,
    max_sim_s: float | None = None,
    prefix: str = "run",
    bridge_config: str | None = EVAL_BRIDGE_CONFIG,
    companion_config: str | None = None,
) -> list[EpisodeSpec]:
    """``runs`` specs differing only by seed (seed0, seed0+1, ...)."""
    track_file = task_path(task)
    track, _ = load_track(track_file)
    if max_sim_s is None:
        n_wp = (laps * track.n_waypoints if laps else waypoints) or track.n_waypoints
        # Generous: 2.5x the time at 250 m/s along the legs flown.
        legs = np.resize(track.leg_lengths_m()[: track.n_waypoints], n_wp)
        max_sim_s = float(2.5 * legs.sum() / 250.0)
    base = EpisodeSpec(
        name="",
        out_dir=str(out_dir),
        pilot=pilot,
        track=track_file,
        aircraft=aircraft,
        laps=laps,
        waypoints=waypoints,
        max_sim_s=max_sim_s,
        wall_timeout_s=max(300.0, max_sim_s),
        bridge_config=bridge_config,
        companion_config=companion_config,
    )
    return [replace(base, name=f"{prefix}{k:02d}", seed=seed0 + k) for k in range(runs)]


def expert_specs(
    *, aircraft: str, task: str, flights: int, laps: int, seed0: int, out_dir: Path,
    bridge_config: str | None = EVAL_BRIDGE_CONFIG, companion_config: str | None = None,
) -> list[EpisodeSpec]:  # fmt: skip
    """The synthetic expert's demonstration flights (seeds seed0, seed0+1, ...)."""
    return evaluation_specs(
        pilot="expert", task=task, out_dir=out_dir, runs=flights, seed0=seed0,
        aircraft=aircraft, laps=laps, prefix=f"expert_{aircraft}_",
        bridge_config=bridge_config, companion_config=companion_config,
    )  # fmt: skip


def expert_result(runs: list[dict], *, seed: int) -> dict:
    """What a set of expert flights gave: per-flight scores, aggregate, tlogs."""
    return {
        "aggregate": aggregate(runs, seed=seed),
        "runs": runs,
        "tlogs": [r["tlog"] for r in runs],
    }


def expert_flights(
    *, aircraft: str, task: str, flights: int, laps: int, seed0: int, out_dir: Path, workers,
    bridge_config: str | None = EVAL_BRIDGE_CONFIG, companion_config: str | None = None,
    executor: ExecutorConfig | None = None,
) -> dict:  # fmt: skip
    """Fly the synthetic expert ``flights`` times; per-flight scores, aggregate, tlogs."""
    specs = expert_specs(
        aircraft=aircraft, task=task, flights=flights, laps=laps, seed0=seed0, out_dir=out_dir,
        bridge_config=bridge_config, companion_config=companion_config,
    )  # fmt: skip
    runs = run_many(specs, workers=workers, desc=f"expert demos ({aircraft})", executor=executor)
    res = expert_result(runs, seed=seed0)
    print_table(f"expert demonstrations, {task}, {aircraft}", res["aggregate"], runs)
    return res


def expert_positions(dataset: str | Path | None, task: str) -> np.ndarray | None:
    """The expert trajectory tau* for a task from a dataset's raw (unmirrored) rows.

    Task 2 is task 1 mirrored, so its tau* is the task-1 demonstrations mirrored
    about the y-axis (x -> -x). No expert trajectory exists for task 3.
    """
    if dataset is None or task == "task3":
        return None
    with np.load(dataset, allow_pickle=False) as z:
        pos = z["position_enu_m"][~z["mirrored"]]
    return pos * np.array([-1.0, 1.0, 1.0]) if task == "task2" else pos


# ---------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "model", help="policy: MODEL.pt (its .policy.npz export), POLICY.npz, expert or neutral"
    )
    p.add_argument("--task", required=True, help="task1, task2, task3 or a track file")
    p.add_argument("--laps", type=int, default=None, help="laps per run (closed tracks)")
    p.add_argument("--waypoints", type=int, default=None, help="waypoints per run")
    p.add_argument("--runs", type=int, default=5, help="seeded runs (default 5)")
    p.add_argument("--seed", type=int, default=1000, help="seed of the first run (default 1000)")
    p.add_argument("--aircraft", default="f16", help="aircraft config name (default f16)")
    p.add_argument("--workers", type=int, default=None, help="parallel flights (default: cores)")
    p.add_argument(
        "--expert-data", default=None, help="dataset .npz whose raw rows are tau* (eq. 13)"
    )
    p.add_argument(
        "--bridge-config",
        default=EVAL_BRIDGE_CONFIG,
        help=f"bridge config of the flights (default {EVAL_BRIDGE_CONFIG}: seeded start jitter)",
    )
    p.add_argument("--out", default="runs/eval", help="output folder (default runs/eval)")
    p.add_argument("--max-sim-s", type=float, default=None, help="sim-time limit per run, s")
    add_executor_arguments(p)


def run(args: argparse.Namespace) -> int:
    try:
        return _run(args)
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1


def _run(args: argparse.Namespace) -> int:
    track_file = task_path(args.task)
    laps, wps = args.laps, args.waypoints
    track, _ = load_track(track_file)
    if laps is None and wps is None:
        laps = 1 if track.closed else None
        wps = None if track.closed else track.n_waypoints
    out = Path(args.out)
    specs = evaluation_specs(
        pilot=pilot_arg(args.model), task=args.task, out_dir=out / "flights", runs=args.runs,
        seed0=args.seed, aircraft=args.aircraft, laps=laps, waypoints=wps,
        max_sim_s=args.max_sim_s, prefix=f"{Path(track_file).stem}_", bridge_config=args.bridge_config,
    )  # fmt: skip
    runs = run_many(
        specs, expert_xyz_m=expert_positions(args.expert_data, args.task), workers=args.workers,
        executor=executor_from_args(args), progress=True,
    )  # fmt: skip
    agg = aggregate(runs, seed=args.seed)
    result = {
        "model": args.model,
        "task": args.task,
        "aircraft": args.aircraft,
        "aggregate": agg,
        "runs": runs,
    }
    path = write_json_atomic(out / f"eval_{Path(track_file).stem}.json", result)
    print_table(f"{args.model} on {args.task} ({args.aircraft})", agg, runs)
    print(f"results: {path}")
    return 0 if agg["completed_runs"] == agg["runs"] else 1
