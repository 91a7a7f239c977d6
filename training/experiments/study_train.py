"""The study's train stage (``study.py``): every set's documented dataset and training
commands (DAgger, the sampling export), run as one command job per set."""

from __future__ import annotations

import logging

from common.errors import BcpilotError
from common.jsonio import read_json

from .executors import CommandJob, make_executor
from .kept import file_sha, is_kept, keep, key
from .study_config import Recipe, StudyConfig
from .study_layout import StudyDir, python_m

log = logging.getLogger("training.experiments.study")


def train_commands(cfg: StudyConfig, sd: StudyDir, recipe: Recipe, j: int) -> list[list[str]]:
    """The documented dataset and train commands for one set (what a user would type),
    then the sampling export where the recipe has one."""
    shared = recipe.policy_of is not None  # only the export: the training is another row's
    cmds = [] if shared else _learn_commands(cfg, sd, recipe, j)
    s = recipe.sampling
    if s is not None:
        export = python_m("training", "export", str(sd.checkpoint(recipe, j)))
        if s.noise:
            export += ["--stick-noise", str(sd.dataset(recipe, j)),
                       "--noise-scale", *map(repr, s.noise_scales)]  # fmt: skip
        export += ["--out", str(sd.policy_file(recipe, j))] if shared else []
        export += ["--noise-offset"] if s.offset else []
        export += ["--noise-state"] if s.noise_state else []
        export += ["--member-per-segment"] if s.member_per_segment else []
        if s.delay_range_s is not None:
            export += ["--delay-range", *map(repr, s.delay_range_s)]
        if s.hand_lag_s is not None:
            export += ["--hand-lag", repr(s.hand_lag_s)]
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
        if d.track is not None:  # the rounds' flights on a training track (a new draw each)
            cmd += ["--track", d.track]
        if d.waypoints_per_flight is not None:
            cmd += ["--waypoints", str(d.waypoints_per_flight)]
        if d.track_flights is not None:  # only the last ones there, the others on the task
            cmd += ["--track-flights", str(d.track_flights)]
        if d.warm_start_epochs is not None:  # rounds 1.. from the round before (issue 18)
            cmd += ["--warm-start-epochs", str(d.warm_start_epochs)]
            if d.warm_start_lr is not None:
                cmd += ["--warm-start-lr", repr(d.warm_start_lr)]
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
    if recipe.policy_of is not None:  # the shared checkpoint and its demonstrations' dataset
        inputs = [str(sd.checkpoint(recipe, j)), str(sd.dataset(recipe, j))]
        return CommandJob(cmds, str(sd.set_dir(recipe, j) / "train.log"), inputs,
                          [str(sd.set_dir(recipe, j))])  # fmt: skip
    demos = read_json(sd.demos(recipe, j) / "demos.json")
    configs = [recipe.train_config, recipe.preprocess_config, recipe.demo_bridge_config]
    inputs = [r["tlog"] for r in demos["runs"] if r["completed"]] + [c for c in configs if c]
    return CommandJob(cmds, str(sd.set_dir(recipe, j) / "train.log"), inputs,
                      [str(sd.set_dir(recipe, j))])  # fmt: skip


def stage_train(cfg: StudyConfig, sd: StudyDir, on_trained=None) -> None:
    """Every set's dataset and training; ``on_trained(recipe, set)`` as each policy lands
    (or is kept), for the flights that may start then (``overlap.EvalAhead``)."""
    on_trained = on_trained or (lambda _recipe, _j: None)
    own = [r for r in cfg.recipes if r.policy_of is None]
    shared = [r for r in cfg.recipes if r.policy_of is not None]
    failed: list[str] = []
    n_jobs = _train_batch(cfg, sd, own, on_trained, failed)
    # rows sharing another's training export its checkpoints once they exist
    n_jobs += _train_batch(cfg, sd, shared, on_trained, failed)
    for line in failed:  # a failed set is a result: its runs count as not completed
        log.error("training failed: %s", line)
    if failed and len(failed) == n_jobs:
        raise BcpilotError("every training failed: " + "; ".join(failed))


def _train_batch(cfg: StudyConfig, sd: StudyDir, recipes: list[Recipe], on_trained,
                 failed: list[str]) -> int:  # fmt: skip
    """Train (or keep) every set of ``recipes`` at once; returns the jobs run, with their
    failures added to ``failed``."""
    by_name = {r.name: r for r in recipes}
    jobs = {(r.name, j): train_job(cfg, sd, r, j) for r in recipes for j in range(cfg.sets)}
    marks = {k: sd.root / k[0] / f"set{k[1]}" / "train.key.json" for k in jobs}
    keys = {}
    for k, job in jobs.items():
        r = by_name[k[0]]
        parts = [job.commands, _demo_keys(sd, cfg, (cfg.trainer_of(r).name, k[1]))]
        if r.policy_of is not None:  # the shared checkpoint's content, once trained
            ck = sd.checkpoint(r, k[1])
            parts.append(file_sha(ck) if ck.is_file() else None)
        keys[k] = key(parts)
    missing = [k for k in jobs if by_name[k[0]].policy_of is not None
               and not sd.checkpoint(by_name[k[0]], k[1]).is_file()]  # fmt: skip
    for k in missing:  # the shared training failed: nothing to export
        failed.append(f"{k[0]} set {k[1]}: {by_name[k[0]].policy_of}'s training left no "
                      f"checkpoint ({sd.checkpoint(by_name[k[0]], k[1])})")  # fmt: skip
        del jobs[k]
    for k in list(jobs):
        r = by_name[k[0]]
        if is_kept(marks[k], keys[k], [sd.policy_file(r, k[1])], fresh=sd.fresh):
            log.info("%s set %d: already trained with the same commands and data: kept", *k)
            del jobs[k]
            on_trained(*k)
    if not jobs:
        return len(missing)
    order = list(jobs)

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
    return len(order) + len(missing)


def _demo_keys(sd: StudyDir, cfg: StudyConfig, k: tuple[str, int]) -> str:
    r = next(r for r in cfg.recipes if r.name == k[0])
    return read_json(sd.demos(r, k[1]) / "demos.json").get("key", "")
