"""``python -m training study``: does behaviour cloning fly, over demonstration sets and seeds?

For each recipe (a row) and each of K independent demonstration sets (a different
expert seed), the documented commands run as a user would run them:

    demos    expert flights (bridge + companion, lockstep; in process, a sample checked
             over MAVLink: ``ExecutorConfig.flights``), recorded as tlogs
    train    python -m training dataset TLOGS --config P ; python -m training train --config T
    eval     every set's policy flies tasks 1-3 from the same N evaluation seeds
    diagnose open-loop error per axis on the other sets' demonstrations, and where each
             flight left the training distribution (``diagnose``)
    summary  per task: runs completed / runs (Wilson interval), d-bar over completed runs
             (bootstrap interval over sets), d-bar tau*, failure reasons; per-set tables;
             study.json, study.png, STUDY.md

Run folder::

    demos/<demo settings>/set<j>/   expert tlogs + demos.json (shared by recipes)
    <recipe>/set<j>/                dataset.npz, policy.pt (+ .policy.npz), logs, eval/<task>/
    flights.json, study.json, study.png, STUDY.md, timings.json, utilisation.json (CPU
    time per stage against wall time x cores: ``utilisation.py``)

Stages re-run alone from the files of the earlier ones (``--stages``), and a stage
re-run keeps the work whose inputs did not change (the same flight specs, the same
commands, the same policy file), so an interrupted study resumes and a new recipe
adds only its own work (``--fresh`` redoes everything). Flights and trainings run in
parallel on all cores. Seeds: ``--seeds dev`` for tuning,
``report`` (default) for figures (``study_config``).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from common.config import to_dict
from common.errors import BcpilotError
from common.jsonio import read_json, write_json_atomic

from . import evaluate, fidelity
from .executors import add_executor_arguments, executor_from_args
from .kept import fly_kept, is_kept, key, stored_flights
from .study_config import StudyConfig, load_study_config
from .study_layout import StudyDir
from .study_summary import summarise, write_markdown
from .study_tables import markdown_table, per_set_tables
from .study_train import stage_train, train_commands, train_job
from .utilisation import StageMeter, write_stage

__all__ = [
    "markdown_table",
    "per_set_tables",
    "run_study",
    "StudyDir",
    "STAGES",
    "train_commands",
    "train_job",
]

log = logging.getLogger("training.experiments.study")
STAGES = ("demos", "train", "eval", "diagnose", "summary")
DEFAULT_CONFIG = "configs/study/default.yaml"
QUICK_CONFIG = "configs/study/quick.yaml"


# ---------------------------------------------------------------------------
# Stages
# ---------------------------------------------------------------------------


def demo_specs(cfg: StudyConfig, sd: StudyDir) -> dict[Path, list]:
    """The expert flights of every demonstration set of every distinct demonstration
    setting, by set folder (on each recipe's training aircraft)."""
    jobs: dict[Path, list] = {}
    for recipe in cfg.recipes:
        for j in range(cfg.sets):
            out = sd.demos(recipe, j)
            if out in jobs:
                continue
            jobs[out] = evaluate.expert_specs(
                aircraft=cfg.train_aircraft_of(recipe), task=cfg.demo_task,
                flights=cfg.flights_of(recipe),
                laps=cfg.laps_of(recipe), seed0=cfg.demo_seed0(j), out_dir=out,
                bridge_config=recipe.demo_bridge_config,
                companion_config=recipe.demo_companion_config,
            )  # fmt: skip
    return jobs


def stage_demos(cfg: StudyConfig, sd: StudyDir) -> None:
    """Every demonstration set of every distinct demonstration setting, in one pool."""
    jobs = demo_specs(cfg, sd)
    keys = {out: key([asdict(s) for s in v]) for out, v in jobs.items()}
    for out in list(jobs):
        if is_kept(out / "demos.json", keys[out], [], fresh=sd.fresh):
            log.info("%s: demonstrations already flown (same specs): kept", out)
            del jobs[out]
    specs = [s for v in jobs.values() for s in v]
    runs = (
        evaluate.run_many(
            specs, workers=cfg.workers, desc="expert demonstrations", executor=cfg.executor
        )
        if specs
        else []  # fmt: skip
    )
    i = 0
    for out, v in jobs.items():
        mine = runs[i : i + len(v)]
        i += len(v)
        res = evaluate.expert_result(mine, seed=v[0].seed)
        res["key"] = keys[out]
        write_json_atomic(out / "demos.json", res)
        bad = [r for r in mine if not r["completed"]]
        for r in bad:
            log.warning("%s: expert flight %s failed (%s)", out, r["name"], r.get("failure"))
        a = res["aggregate"]
        log.info("%s: %d/%d expert flights completed, d-bar %.1f m", out,
                 a["completed_runs"], a["runs"], a["d_bar_m"])  # fmt: skip


def eval_specs(cfg: StudyConfig, sd: StudyDir) -> list[tuple[dict, object, np.ndarray | None]]:
    """(where, spec, expert trajectory) for every flight of the study."""
    out = []
    for recipe in cfg.recipes:
        for j in range(cfg.sets):
            # the export the companion flies; it may be missing (a failed training): those
            # runs become "no policy" results in stage_eval
            policy = sd.policy(recipe, j)
            npz = policy.with_suffix(".policy.npz") if policy.suffix == ".pt" else policy
            pilot = f"bc:{npz}"
            dataset = sd.dataset(recipe, j)
            for t in cfg.eval_tasks:
                specs = evaluate.evaluation_specs(
                    pilot=pilot, task=t.task, out_dir=sd.set_dir(recipe, j) / "eval" / t.task,
                    runs=1, seed0=0, aircraft=cfg.aircraft_of(recipe), laps=t.laps,
                    waypoints=t.waypoints if t.laps is None else None, prefix=f"{t.task}_",
                )  # fmt: skip
                expert = evaluate.expert_positions(dataset if dataset.is_file() else None, t.task)
                for n, seed in enumerate(cfg.eval_seeds()):
                    spec = replace(specs[0], name=f"{t.task}_{n:02d}", seed=seed)
                    out.append(({"recipe": recipe.name, "set": j, "task": t.task}, spec, expert))
    return out


def _no_policy_record(where: dict, spec) -> dict:
    """A run that could not be flown because the set has no policy (its training failed)."""
    return {**where, "name": spec.name, "seed": spec.seed, "exit_code": -3, "completed": False,
            "exit_reason": "no policy", "failure": f"no policy: training failed (see "
            f"{Path(spec.out_dir).parent.parent / 'train.log'})", "waypoints_passed": 0, "laps": 0,
            "passing_distances_m": [], "d_bar_m": float("nan"), "wall_s": 0.0, "tlog": ""}  # fmt: skip


def _eval_items(cfg: StudyConfig, sd: StudyDir) -> tuple[list, dict[int, dict]]:
    """The eval stage's ``(where, spec, expert)`` items, and the records of those that
    cannot fly because their set has no policy (by item index)."""
    items = eval_specs(cfg, sd)
    missing = {
        i: _no_policy_record(where, s)
        for i, (where, s, _) in enumerate(items)
        if not Path(s.pilot.removeprefix("bc:")).is_file()
    }
    return items, missing


def stage_eval(
    cfg: StudyConfig, sd: StudyDir, *, fresh: bool | None = None, expert_fresh: bool | None = None
) -> None:
    """Every set's evaluation flights, then the expert's row (``fresh``, ``expert_fresh``:
    None follows the run's ``--fresh``; False keeps what this run flew ahead, during
    training)."""
    fresh = sd.fresh if fresh is None else fresh
    items, missing = _eval_items(cfg, sd)
    fly_kept(items, sd.flights, fresh=fresh, unflyable=missing, workers=cfg.workers,
             desc="study flights", executor=cfg.executor)  # fmt: skip
    if cfg.expert_row:  # the expert as a row: the same flights, flown by the expert
        fidelity.fly_expert(cfg, sd, items, fresh=expert_fresh)


def _eval_flights(cfg: StudyConfig, sd: StudyDir) -> list[dict]:
    """This config's evaluation flights, read from the run folder by their keys (so a
    ``--stages summary`` or ``diagnose`` run in a folder other configs flew in too reads
    this config's flights); a clear error where they have not been flown."""
    if not sd.flights.is_file():
        raise BcpilotError(f"{sd.flights}: no evaluation flights in {sd.root}; run the "
                           "demos, train and eval stages first")  # fmt: skip
    items, missing = _eval_items(cfg, sd)
    return stored_flights(items, sd.flights, unflyable=missing, what="evaluation flights")


def _expert_flights(cfg: StudyConfig, sd: StudyDir) -> list[dict] | None:
    """The expert row's flights of this config (None where the row is off or not flown)."""
    store = fidelity.expert_store(sd.root)
    if not cfg.expert_row or not store.is_file():
        return None
    items = fidelity.expert_items(eval_specs(cfg, sd), sd.root)
    return stored_flights(items, store, what="expert-row flights")


def stage_summary(cfg: StudyConfig, sd: StudyDir, command: str = "") -> dict:
    from . import plots  # matplotlib only when plotting

    flights = _eval_flights(cfg, sd)
    demos = {r.name: [read_json(sd.demos(r, j) / "demos.json") for j in range(cfg.sets)]
             for r in cfg.recipes}  # fmt: skip
    result = summarise(cfg, flights, demos)
    result["command"] = command
    result["likeness"] = fidelity.summarise(cfg, sd, flights, _expert_flights(cfg, sd))
    write_json_atomic(sd.result, result)
    plots.study_plot(sd.plot, result, flights)
    write_markdown(sd, result, command)
    print(
        "\n".join(["", f"study ({result['seed_range']} seeds): {sd.root}", *markdown_table(result)])
    )
    return result


# ---------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", default=None, help=f"study config (default {DEFAULT_CONFIG})")
    p.add_argument(
        "--quick", action="store_true", help=f"smoke test with small counts ({QUICK_CONFIG})"
    )
    p.add_argument("--seeds", choices=["dev", "report"], default=None,
                   help="seed range: dev (tuning) or report (figures); default from the config")  # fmt: skip
    p.add_argument("--run-dir", default=None, help="run folder (default runs/study[-quick|-dev])")
    p.add_argument("--stages", default=",".join(STAGES),
                   help=f"comma-separated stages, in order (default all: {','.join(STAGES)})")  # fmt: skip
    p.add_argument("--sets", type=int, default=None, help="override K (demonstration sets)")
    p.add_argument("--runs", type=int, default=None, help="override N (seeds per set and task)")
    p.add_argument(
        "--recipes", default=None, help="comma-separated recipe names to run (default all)"
    )
    p.add_argument("--workers", type=int, default=None, help="parallel flights (default: cores)")
    p.add_argument("--fresh", action="store_true",
                   help="redo every stage's work even where the run folder already has it")  # fmt: skip
    add_executor_arguments(p)


def load_from_args(args: argparse.Namespace) -> tuple[str, StudyConfig]:
    path = args.config or (QUICK_CONFIG if args.quick else DEFAULT_CONFIG)
    over: dict = {}
    if args.seeds:
        over["seed_range"] = args.seeds
    if args.sets is not None:
        over["sets"] = args.sets
    if args.runs is not None:
        over["runs_per_task"] = args.runs
    if args.workers is not None:
        over["workers"] = args.workers
    cfg = load_study_config(path, over)
    cfg = replace(cfg, executor=executor_from_args(args, cfg.executor))
    if args.recipes:
        want = [r.strip() for r in args.recipes.split(",") if r.strip()]
        have = {r.name: r for r in cfg.recipes}
        missing = [w for w in want if w not in have]
        if missing:
            raise BcpilotError(f"{path}: no recipe named {missing}; recipes: {sorted(have)}")
        cfg = replace(cfg, recipes=tuple(have[w] for w in want))
    return path, cfg


def repeat_command(argv: list[str]) -> str:
    """The command that repeats a study run: its arguments without ``--stages`` (a run of
    some stages only re-used the rest, so the whole study is what repeats its figures)."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == "--stages":
            skip = True
        elif not a.startswith("--stages="):
            out.append(a)
    return " ".join(["python -m training study", *out])


def run_study(
    cfg: StudyConfig, root: Path, stages: list[str], command: str, *, fresh: bool = False
) -> dict:
    """Run ``stages`` of a study into ``root``; returns the stage timings (s)."""
    unknown = [s for s in stages if s not in STAGES]
    if unknown:
        raise BcpilotError(f"unknown stage(s) {unknown}; stages are {list(STAGES)}")
    sd = StudyDir(root, fresh=fresh)
    root.mkdir(parents=True, exist_ok=True)
    write_json_atomic(sd.config, {"config": to_dict(cfg), "command": command})
    timings = read_json(sd.timings) if sd.timings.exists() else {}
    # in-process flights of trained sets fly while the others still train (overlap.py)
    ahead = "train" in stages and "eval" in stages and cfg.executor.flights == "inprocess"
    flown_ahead = None
    for stage in stages:
        log.info("=== study stage %s ===", stage)
        extra = {}
        with StageMeter() as meter:
            if stage == "summary":
                stage_summary(cfg, sd, command)
            elif stage == "diagnose":
                from .diagnose import diagnose

                diagnose(cfg, sd, _eval_flights(cfg, sd), fresh=fresh)
            elif stage == "train" and ahead:
                flown_ahead = _train_with_eval_ahead(cfg, sd)
                extra["eval_flights_flown_ahead"] = flown_ahead["flights"]
            elif stage == "eval":
                kept = flown_ahead or {}
                stage_eval(cfg, sd, fresh=False if kept.get("clone") else None,
                           expert_fresh=False if kept.get("expert") else None)  # fmt: skip
            else:
                {"demos": stage_demos, "train": stage_train}[stage](cfg, sd)
        timings[stage] = meter.wall_s
        write_json_atomic(sd.timings, timings)
        write_stage(sd.root / "utilisation.json", stage, meter, **extra)
        print(f"[study] stage {stage:<8} {timings[stage]:7.1f} s, CPU {meter.cpu_s:7.1f} s "
              f"({meter.utilisation:.0%} of {meter.cores} cores)", file=sys.stderr)  # fmt: skip
    return timings


def _train_with_eval_ahead(cfg: StudyConfig, sd: StudyDir) -> dict:
    """The train stage, with the expert's row and each trained set's evaluation flights
    flown beside it: how many, and which stores they went to."""
    from .overlap import EvalAhead

    def items_of(recipe: str, j: int) -> list:
        return [it for it in eval_specs(cfg, sd) if (it[0]["recipe"], it[0]["set"]) == (recipe, j)
                and Path(it[1].pilot.removeprefix("bc:")).is_file()]  # fmt: skip

    ahead = EvalAhead(items_of, sd.flights, fresh=sd.fresh, executor=cfg.executor)
    if cfg.expert_row:  # needs no policy: it may fly from the start
        ahead.add("the expert's row", fidelity.expert_items(eval_specs(cfg, sd), sd.root),
                  fidelity.expert_store(sd.root))  # fmt: skip
    try:
        stage_train(cfg, sd, on_trained=ahead.trained)
    finally:
        flown = ahead.finish()
    log.info("%d evaluation flights flew during training", flown)
    return {
        "flights": flown,
        "clone": ahead.wrote(sd.flights),
        "expert": ahead.wrote(fidelity.expert_store(sd.root)),
    }


def run(args: argparse.Namespace) -> int:
    try:
        path, cfg = load_from_args(args)
        default_dir = (
            "runs/study"
            + ("-quick" if args.quick else "")
            + ("-dev" if cfg.seed_range == "dev" else "")
        )
        root = Path(args.run_dir or default_dir)
        command = repeat_command(sys.argv[2:]) if len(sys.argv) > 2 else ""
        stages = [s.strip() for s in args.stages.split(",") if s.strip()]
        t0 = time.monotonic()
        timings = run_study(
            cfg,
            root,
            stages,
            command.strip() or f"python -m training study --config {path}",
            fresh=bool(args.fresh),
        )
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    print("\nstage timings (wall, s):")
    for s in stages:
        print(f"  {s:<8} {timings[s]:7.1f}")
    print(f"  {'total':<8} {time.monotonic() - t0:7.1f}")
    print(f"results: {root / 'study.json'}, {root / 'STUDY.md'}, {root / 'study.png'}")
    return 0
