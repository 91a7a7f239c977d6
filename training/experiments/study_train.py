"""The study's train stage (``study.py``): every set's documented dataset and training
commands (DAgger, the sampling export), run as one command job per set."""

from __future__ import annotations

import logging

from common.errors import BcpilotError
from common.jsonio import read_json

from .executors import CommandJob, make_executor
from .kept import is_kept, keep, key
from .study_config import Recipe, StudyConfig
from .study_layout import StudyDir, python_m

log = logging.getLogger("training.experiments.study")


def train_commands(cfg: StudyConfig, sd: StudyDir, recipe: Recipe, j: int) -> list[list[str]]:
    """The documented dataset and train commands for one set (what a user would type),
    then the sampling export where the recipe has one."""
    cmds = _learn_commands(cfg, sd, recipe, j)
    s = recipe.sampling
    if s is not None:
        export = python_m("training", "export", str(sd.policy(recipe, j)), "--stick-noise",
                           str(sd.dataset(recipe, j)), "--noise-scale", repr(s.noise_scale))  # fmt: skip
        export += ["--noise-offset"] if s.offset else []
        export += ["--member-per-segment"] if s.member_per_segment else []
        cmds.append(export)
    return cmds


def _learn_commands(cfg: StudyConfig, sd: StudyDir, recipe: Recipe, j: int) -> list[list[str]]:
    demos = read_json(sd.demos(recipe, j) / "demos.json")
    tlogs = [r["tlog"] for r in demos["runs"] if r["completed"]]
    if not tlogs:
        raise BcpilotError(f"{sd.demos(recipe, j)}: no completed expert flight to learn from")
    if recipe.dagger is not None:
        d = recipe.dagger
        cmd = python_m(
            "training", "dagger", *tlogs, "--out-dir", str(sd.set_dir(recipe, j) / "dagger"),
            "--rounds", str(d.rounds), "--flights", str(d.flights_per_round),
            "--laps", str(d.laps_per_flight), "--task", cfg.demo_task,
            "--aircraft", cfg.train_aircraft_of(recipe),
            "--config", recipe.train_config, "--preprocess-config", recipe.preprocess_config,
            "--seed", str(cfg.train_seed(j)), "--flight-seed", str(cfg.dagger_seed0(j)),
            "--workers", "1",
            *(["--shadow", d.shadow] if d.shadow != "expert" else []),
            # its flights are training data: the study checks the path on its own stages'
            "--flight-path", cfg.executor.flights, "--mavlink-check", "0",
        )  # fmt: skip
        if recipe.demo_bridge_config:
            cmd += ["--bridge-config", recipe.demo_bridge_config]
        if d.select_candidates > 1:
            cmd += ["--select-candidates", str(d.select_candidates),
                    "--select-flights", str(d.select_flights)]  # fmt: skip
        return [cmd + (["--epochs", str(recipe.epochs)] if recipe.epochs is not None else [])]
    data, policy = sd.dataset(recipe, j), sd.policy(recipe, j)
    train = python_m(
        "training", "train", str(data), "--config", recipe.train_config, "--out", str(policy),
        "--seed", str(cfg.train_seed(j)), "--no-progress",
    )  # fmt: skip
    if recipe.epochs is not None:
        train += ["--epochs", str(recipe.epochs)]
    return [
        python_m(
            "training",
            "dataset",
            *tlogs,
            "--out",
            str(data),
            "--config",
            recipe.preprocess_config,
            "--no-progress",
        ),  # fmt: skip
        train,
    ]


def train_job(cfg: StudyConfig, sd: StudyDir, recipe: Recipe, j: int) -> CommandJob:
    """One set's commands, the files they read and the folder they write."""
    cmds = train_commands(cfg, sd, recipe, j)
    demos = read_json(sd.demos(recipe, j) / "demos.json")
    configs = [recipe.train_config, recipe.preprocess_config, recipe.demo_bridge_config]
    inputs = [r["tlog"] for r in demos["runs"] if r["completed"]] + [c for c in configs if c]
    return CommandJob(cmds, str(sd.set_dir(recipe, j) / "train.log"), inputs,
                      [str(sd.set_dir(recipe, j))])  # fmt: skip


def stage_train(cfg: StudyConfig, sd: StudyDir, on_trained=None) -> None:
    """Every set's dataset and training; ``on_trained(recipe, set)`` as each policy lands
    (or is kept), for the flights that may start then (``overlap.EvalAhead``)."""
    on_trained = on_trained or (lambda _recipe, _j: None)
    jobs = {(r.name, j): train_job(cfg, sd, r, j) for r in cfg.recipes for j in range(cfg.sets)}
    marks = {k: sd.root / k[0] / f"set{k[1]}" / "train.key.json" for k in jobs}
    keys = {k: key([job.commands, _demo_keys(sd, cfg, k)]) for k, job in jobs.items()}
    for k in list(jobs):
        r = next(r for r in cfg.recipes if r.name == k[0])
        if is_kept(marks[k], keys[k], [sd.policy(r, k[1])], fresh=sd.fresh):
            log.info("%s set %d: already trained with the same commands and data: kept", *k)
            del jobs[k]
            on_trained(*k)
    if not jobs:
        return
    order = list(jobs)
    failed = []

    def landed(i: int, res) -> None:
        k = order[i]
        if res.code:
            failed.append(f"{k[0]} set {k[1]}: exit {res.code} from {res.failed_command}")
        else:
            log.info("trained %s set %d", *k)
            keep(marks[k], keys[k], commands=jobs[k].commands)
            on_trained(*k)

    ex = make_executor(cfg.executor, workers=cfg.workers)
    ex.commands([jobs[k] for k in order], desc="datasets + training", progress=True,
                on_result=landed)  # fmt: skip
    for line in failed:  # a failed set is a result: its runs count as not completed
        log.error("training failed: %s", line)
    if failed and len(failed) == len(jobs):
        raise BcpilotError("every training failed: " + "; ".join(failed))


def _demo_keys(sd: StudyDir, cfg: StudyConfig, k: tuple[str, int]) -> str:
    r = next(r for r in cfg.recipes if r.name == k[0])
    return read_json(sd.demos(r, k[1]) / "demos.json").get("key", "")
