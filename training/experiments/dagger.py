"""``python -m training dagger``: DAgger with the expert as a shadow pilot.

Ross, Gordon and Bagnell, "A Reduction of Imitation Learning and Structured
Prediction to No-Regret Online Learning" (AISTATS 2011): the policy flies, the
expert labels the states the *policy* reaches, the labels are aggregated and the
policy is retrained. The paper names compounding errors off the demonstrated
states as behaviour cloning's main weakness; this is the standard remedy.

    round 0   dataset from the demonstrations (labels auto) -> train -> policy 0
    round r   fly policy r-1 with ``--shadow expert`` (real bridge + companion)
              -> dataset from demonstrations + every round's tlogs (labels auto:
                 the shadow's DEBUG_VECT SHADOW where a log has them, RC elsewhere)
              -> train -> policy r

Every step is a documented command (``python -m companion ... --shadow expert``,
``python -m training dataset ... --labels auto``, ``python -m training train``); the
``python -m training`` ones run in this process (``run_training_here``: the same code, the
same weights, without a fresh interpreter importing torch for each).
Round r's dataset re-reads every earlier round's tlogs: each comes from the columns and
samples cached beside it (``common.tlogcols``, ``training.dataset.log_samples``; keyed
by the log's sha256, the config and the code), so only the new flights are decoded and
run through the StatePipeline, and the dataset is the same as a fresh build.
A person can be the shadow instead of the expert: fly the policy with the
companion and record a ground-station joystick as labels (docs/training.md).

    --base BASE.pt   DAgger on a new aircraft from a pretrained policy (issue 20): round 0
              is BASE itself (no training), round r flies policy r-1 on ``--aircraft``
              with that aircraft's expert as the shadow, and policy r is
              ``python -m training finetune BASE DATASET`` on the aggregate of the new
              aircraft's demonstrations and every round's flights (with the fine-tuning
              levers given: --replay, --anchor-l2sp, ...), always from BASE.

    select    (``select_candidates`` > 1) networks trained on the last round's data
              with seeds seed, seed + 1000, ... each fly ``select_flights`` flights of
              the demonstration task on the same seeds; the best in closed loop is
              kept (most flights completed, then most waypoints, then lowest d-bar),
              not the lowest validation loss (the paper: loss does not predict flight)

Output folder: ``round<r>/`` (tlogs of the policy's flights, dataset.npz,
policy.pt + .policy.npz, train.log), ``select/`` (the candidates and their flights),
``policy.pt`` (the last round's or the selected one, also exported) and
``dagger.json`` (what each round flew and learned from, and the selection).

An interrupted loop resumes: a round's training with the same commands on the same
logs, and a flight with the same spec and policy, are kept (``kept``).
"""

from __future__ import annotations

import argparse
import logging
import math
import shlex
import shutil
import subprocess
import sys
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from common.config import to_dict
from common.errors import BcpilotError
from common.jsonio import write_json_atomic

from . import evaluate
from .dagger_flights import round_specs
from .executors import ExecutorConfig, add_executor_arguments, executor_from_args
from .kept import file_sha, fly_kept, key, step_kept

log = logging.getLogger("training.experiments.dagger")


def policy_path_for(checkpoint: Path) -> Path:
    """MODEL.pt -> MODEL.policy.npz (training.checkpoint's rule, without importing torch)."""
    return checkpoint.with_name(checkpoint.stem + ".policy.npz")


#: Candidate c of the selection trains with seed + this * c (apart from other sets' seeds).
CANDIDATE_SEED_STRIDE = 1000


@dataclass(frozen=True)
class DaggerSettings:
    """The DAgger loop (a recipe's ``dagger`` block in configs/study/*.yaml)."""

    rounds: int = 2
    """Rounds after the initial behaviour cloning (0 = plain BC)."""
    flights_per_round: int = 2
    """Policy flights per round, each labelled by the shadow expert."""
    laps_per_flight: int = 3
    """Laps of the demonstration task per flight (a crash ends a flight early)."""
    shadow: str = "expert"
    """The shadow pilot (companion --shadow)."""
    select_candidates: int = 1
    """Networks trained on the last round's data (training seeds seed + 1000 c, c = 0, 1, ...);
    more than one: the best of them in closed-loop flights is kept."""
    select_flights: int = 2
    """Flights of the demonstration task per candidate (the same seeds for each)."""
    track: str | None = None
    """What the rounds' flights fly: a task or a track file; default the demonstration
    task. A ``random_turns`` track file (configs/tracks/train_random_turns.yaml) is drawn
    anew for every flight, seeded by its bridge seed (``flight_tracks``): a training track,
    never an evaluation task. The selection's flights stay on the demonstration task."""
    waypoints_per_flight: int | None = None
    """Waypoints per flight instead of laps (an open track, as ``random_turns`` is)."""
    track_flights: int | None = None
    """With ``track``: how many of each round's flights fly it (the last ones); the others
    fly the demonstration task, ``laps_per_flight`` laps each, as without ``track``
    (``waypoints_per_flight`` is then the track flights' alone). None: every flight."""
    warm_start_epochs: int | None = None
    """Warm-started rounds (a recipe change, issue 18): round r >= 1 trains this many epochs
    from round r - 1's policy (``training train --init``) on the aggregate, its learning rate
    going on from where the rounds before left it (lr0 decay^(epochs trained so far)), as one
    training that sees more data as it goes. None: every round trains from scratch for the
    config's epochs (the paper's DAgger)."""
    warm_start_lr: float | None = None
    """With ``warm_start_epochs``: the learning rate every warm round starts at (then decaying
    by the config's factor per epoch), instead of the schedule gone on from the rounds before
    (None)."""

    def __post_init__(self) -> None:
        if not (self.shadow in ("expert", "neutral") or self.shadow.startswith(("expert:", "bc:"))):
            raise ValueError(f"shadow {self.shadow!r}: use expert, expert:no-tremor, "
                             "expert:decision, neutral or bc:POLICY.npz")  # fmt: skip
        for name in ("rounds", "flights_per_round", "laps_per_flight", "select_candidates",
                     "select_flights"):  # fmt: skip
            if getattr(self, name) < (0 if name == "rounds" else 1):
                raise ValueError(f"dagger.{name} is too small: {getattr(self, name)}")
        # round r flight f is seed + 100 r + f, the selection's are round rounds + 1's
        if self.rounds + (self.select_candidates > 1) > 9:
            raise ValueError(f"dagger.rounds is too large for the seed layout: {self.rounds}")
        if self.waypoints_per_flight is not None and self.waypoints_per_flight < 1:
            raise ValueError(
                f"dagger.waypoints_per_flight is too small: {self.waypoints_per_flight}"
            )
        if self.warm_start_lr is not None and self.warm_start_epochs is None:
            raise ValueError("dagger.warm_start_lr needs dagger.warm_start_epochs")
        if self.track_flights is not None:
            if self.track is None:
                raise ValueError("dagger.track_flights needs dagger.track (the track they fly)")
            if not 1 <= self.track_flights <= self.flights_per_round:
                raise ValueError(f"dagger.track_flights must be 1..flights_per_round "
                                 f"({self.flights_per_round}), got {self.track_flights}")  # fmt: skip
        if self.warm_start_epochs is not None:
            if self.warm_start_epochs < 1:
                raise ValueError(f"dagger.warm_start_epochs is too small: "
                                 f"{self.warm_start_epochs}")  # fmt: skip
            if self.warm_start_lr is not None and not self.warm_start_lr > 0:
                raise ValueError(f"dagger.warm_start_lr must be > 0, got {self.warm_start_lr}")
            if self.select_candidates > 1:
                raise ValueError("dagger.warm_start_epochs with select_candidates > 1: the "
                                 "candidates would train from scratch beside a warm-started "
                                 "round; use one or the other")  # fmt: skip
        for name in ("flights_per_round", "select_flights"):
            if getattr(self, name) > 100:
                raise ValueError(f"dagger.{name} is too large for the seed layout: "
                                 f"{getattr(self, name)} (at most 100)")  # fmt: skip


#: The log format of ``python -m training`` (its ``logging.basicConfig``).
_LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"


def _run(cmd: list[str], log_file) -> None:
    """Run a documented command, its output into ``log_file``; BcpilotError unless it exits 0.
    ``python -m training ...`` runs in this process (``run_training_here``)."""
    log_file.write("$ " + " ".join(cmd) + "\n")
    log_file.flush()
    if cmd[:3] == [sys.executable, "-m", "training"]:
        code = run_training_here(cmd[3:], log_file)
    else:
        code = subprocess.run(cmd, stdout=log_file, stderr=subprocess.STDOUT).returncode
    if code != 0:
        raise BcpilotError(f"exit {code} from {' '.join(cmd)} (see {log_file.name})")


def run_training_here(argv: list[str], log_file) -> int:
    """``python -m training ARGV`` in this process, its exit code returned: the same
    ``training.__main__.main``, its log lines, prints and any traceback written to
    ``log_file`` as the command's own process would write them, this process's logging
    handlers set aside meanwhile. A DAgger loop runs six such commands (a dataset and a
    training per round); a fresh interpreter for each spent about 2.5 s importing torch
    and the training code per training (BENCHMARKS.md). The trained weights are the
    same bit for bit (tests/training/experiments/test_dagger.py): each training seeds its
    own generator and sets torch's threads and determinism itself."""
    from contextlib import redirect_stderr, redirect_stdout

    from training.__main__ import main

    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    here = logging.StreamHandler(log_file)
    here.setFormatter(logging.Formatter(_LOG_FORMAT))
    root.handlers = [here]
    root.setLevel(logging.DEBUG if {"-v", "--verbose"} & set(argv[:1]) else logging.INFO)
    try:
        with redirect_stdout(log_file), redirect_stderr(log_file):
            return int(main(argv))
    except SystemExit as exc:  # argparse's errors, or a command's sys.exit
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except Exception:  # noqa: BLE001 - the command failed: its traceback, as a process's
        log_file.write(traceback.format_exc())
        return 1
    finally:
        root.handlers, root.level = handlers, level
        log_file.flush()


def train_command(
    data: Path, out: Path, *, train_config: str, seed: int, epochs: int | None,
    base_policy: Path | None = None, finetune_args: Sequence[str] = (),
    init: Path | None = None, lr: float | None = None,
) -> list[str]:  # fmt: skip
    """``training train DATA`` or, from a pretrained policy, ``training finetune BASE DATA``
    with the fine-tuning levers ``finetune_args``; ``init`` (a warm start, ``train --init``)
    and ``lr`` (where the schedule starts) are added where given."""
    py = [sys.executable, "-m", "training"]
    if base_policy is None:
        cmd = [*py, "train", str(data)]
    else:
        cmd = [*py, "finetune", str(base_policy), str(data)]
    cmd += ["--config", train_config, "--out", str(out), "--seed", str(seed), "--no-progress"]
    if epochs is not None:
        cmd += ["--epochs", str(epochs)]
    if init is not None:
        cmd += ["--init", str(init)]
    if lr is not None:
        cmd += ["--lr", repr(float(lr))]
    return cmd + ([*finetune_args] if base_policy is not None else [])


def _reads(base_policy: Path | None, init: Path | None = None) -> list:
    """What a training reads besides its logs (kept keys without a base are as before)."""
    return [file_sha(p) for p in (base_policy, init) if p is not None]


def dataset_and_train(
    tlogs: list[str], out_dir: Path, *, preprocess_config: str, train_config: str, seed: int,
    epochs: int | None, log_file, base_policy: Path | None = None,
    finetune_args: Sequence[str] = (), init: Path | None = None, lr: float | None = None,
    fresh: bool = False,
) -> Path:  # fmt: skip
    """The documented dataset (labels auto) and train (or, with ``base_policy``, finetune;
    with ``init``, a warm start) commands; returns the checkpoint. Kept where the same
    commands already ran on the same logs (an interrupted loop resumes at the round it
    stopped in)."""
    data, policy = out_dir / "dataset.npz", out_dir / "policy.pt"
    py = [sys.executable, "-m", "training"]
    dataset = [*py, "dataset", *tlogs, "--out", str(data), "--config", preprocess_config,
               "--labels", "auto", "--no-progress"]  # fmt: skip
    train = train_command(data, policy, train_config=train_config, seed=seed, epochs=epochs,
                          base_policy=base_policy, finetune_args=finetune_args, init=init,
                          lr=lr)  # fmt: skip

    def do() -> None:
        _run(dataset, log_file)
        _run(train, log_file)

    step_kept(out_dir / "train.key.json",
              key([dataset, train, [file_sha(t) for t in tlogs], *_reads(base_policy, init)]),
              [data, policy, policy.with_suffix(".policy.npz")],
              do, what=f"{out_dir} training", fresh=fresh)  # fmt: skip
    return policy


def warm_schedule(train_config: str, epochs: int | None, warm: int):
    """Round r's starting learning rate in a warm-started loop: the config's schedule
    (lr0 decay^(e - 1) at epoch e) gone on through round 0's epochs (``epochs`` or the
    config's) and r - 1 warm rounds of ``warm`` epochs, lr0 decay^(E0 + warm (r - 1))."""
    from training.config import load_train_config

    cfg = load_train_config(train_config)
    e0 = cfg.epochs if epochs is None else epochs
    return lambda r: cfg.optim.lr * cfg.optim.lr_decay ** (e0 + warm * (r - 1))


def fly_round(
    specs: list, store: Path, *, workers: int | None, desc: str, progress: bool,
    executor: ExecutorConfig | None = None, fresh: bool = False,
) -> list[dict]:  # fmt: skip
    """Fly ``specs``, keeping the flights ``store`` already holds (same spec and policy)."""
    return fly_kept([({}, s, None) for s in specs], store, workers=workers, desc=desc,
                    progress=progress, executor=executor, fresh=fresh)  # fmt: skip


def flight_rank(flights: list[dict]) -> tuple:
    """Sort key of a candidate's closed-loop flights (smaller is better): most flights
    completed, then most waypoints passed, then the lowest mean d-bar of its flights."""
    done = sum(bool(f.get("completed")) for f in flights)
    passed = sum(int(f.get("waypoints_passed") or 0) for f in flights)
    d = [float(f["d_bar_m"]) for f in flights
         if f.get("d_bar_m") is not None and math.isfinite(float(f["d_bar_m"]))]  # fmt: skip
    return (-done, -passed, sum(d) / len(d) if d else math.inf)


FLIGHT_KEYS = ("name", "seed", "completed", "waypoints_passed", "d_bar_m", "failure", "tlog")


def fly_candidates(
    policies: list[Path], out_dir: Path, *, aircraft: str, task: str, runs: int,
    flight_seed: int, laps: int | None = None, waypoints: int | None = None,
    bridge_config: str | None, workers: int | None, progress: bool,
    executor: ExecutorConfig | None = None, fresh: bool = False,
) -> tuple[list[list[dict]], int]:  # fmt: skip
    """Fly every policy ``runs`` times on the same seeds (flight_seed, flight_seed + 1, ...)
    into ``out_dir/cand<c>/``; (each candidate's flights, the index of the best by
    ``flight_rank``). Flights already flown with the same spec and policy are kept."""
    flown = []
    for c, pol in enumerate(policies):
        specs = evaluate.evaluation_specs(
            pilot=evaluate.pilot_arg(str(pol)), task=task, out_dir=out_dir / f"cand{c}",
            aircraft=aircraft, runs=runs, seed0=flight_seed, laps=laps, waypoints=waypoints,
            prefix="select_", bridge_config=bridge_config,
        )  # fmt: skip
        res = fly_round(specs, out_dir / f"cand{c}" / "flights.json", workers=workers,
                        desc=f"select candidate {c}", progress=progress, executor=executor,
                        fresh=fresh)  # fmt: skip
        flown.append([{k: f.get(k) for k in FLIGHT_KEYS} for f in res])
    return flown, min(range(len(flown)), key=lambda i: flight_rank(flown[i]))


def select_by_flights(
    data: Path, first: Path, out_dir: Path, settings: DaggerSettings, *, aircraft: str, task: str,
    train_config: str, seed: int, flight_seed: int, epochs: int | None, bridge_config: str | None,
    workers: int | None, progress: bool, log_file, base_policy: Path | None = None,
    finetune_args: Sequence[str] = (), executor: ExecutorConfig | None = None,
) -> tuple[Path, dict]:  # fmt: skip
    """Train candidates 1.. on ``data`` (candidate 0 is ``first``; with ``base_policy`` each
    fine-tunes it), fly each on the same seeds and return the best policy and the record of
    the selection."""
    candidates = [first]
    for c in range(1, settings.select_candidates):
        out = out_dir / f"cand{c}" / "policy.pt"
        cmd = train_command(data, out, train_config=train_config,
                            seed=seed + CANDIDATE_SEED_STRIDE * c, epochs=epochs,
                            base_policy=base_policy, finetune_args=finetune_args)  # fmt: skip
        step_kept(out.with_name("train.key.json"), key([cmd, file_sha(data), *_reads(base_policy)]),
                  [out, out.with_suffix(".policy.npz")], lambda cmd=cmd: _run(cmd, log_file),
                  what=f"select: candidate {c}")  # fmt: skip
        candidates.append(out)
    flown, best = fly_candidates(
        candidates, out_dir, aircraft=aircraft, task=task, runs=settings.select_flights,
        flight_seed=flight_seed, laps=settings.laps_per_flight, bridge_config=bridge_config,
        workers=workers, progress=progress, executor=executor,
    )  # fmt: skip
    rows = [
        {"candidate": c, "seed": seed + CANDIDATE_SEED_STRIDE * c, "policy": str(pol),
         "flights": flights}
        for c, (pol, flights) in enumerate(zip(candidates, flown, strict=True))
    ]  # fmt: skip
    for r in rows:
        log.info("select: candidate %d (seed %d): %d/%d flights completed%s", r["candidate"],
                 r["seed"], sum(bool(f["completed"]) for f in r["flights"]), len(r["flights"]),
                 "  <- kept" if r["candidate"] == best else "")  # fmt: skip
    return candidates[best], {"candidates": rows, "selected": best}


def run_dagger(
    demo_tlogs: list[str], out_dir: Path, settings: DaggerSettings, *, aircraft: str = "f16",
    task: str = "task1", preprocess_config: str = "configs/train/preprocess.yaml",
    train_config: str = "configs/train/paper.yaml", seed: int = 0, flight_seed: int = 30000,
    epochs: int | None = None, bridge_config: str | None = evaluate.EVAL_BRIDGE_CONFIG,
    workers: int | None = 1, progress: bool = False, base_policy: str | Path | None = None,
    finetune_args: Sequence[str] = (), executor: ExecutorConfig | None = None,
    fresh: bool = False,
) -> dict:  # fmt: skip
    """Rounds of fly -> relabel -> aggregate -> retrain; returns the record (dagger.json).
    Round r's flights use bridge seeds flight_seed + 100 r + f.

    ``base_policy``: DAgger from a pretrained policy (a new aircraft, issue 20): round 0's
    policy is that checkpoint, untouched, and every round's policy fine-tunes it (with
    ``finetune_args``, e.g. ["--replay", SRC, "--replay-fraction", "0.3"]) on the aggregate
    of ``demo_tlogs`` and the rounds' flights."""
    if not demo_tlogs:
        raise BcpilotError("dagger: no demonstration tlogs")
    out_dir.mkdir(parents=True, exist_ok=True)
    tlogs = [str(t) for t in demo_tlogs]
    rounds = []
    base = None if base_policy is None else Path(base_policy)
    if base is not None and not base.is_file():
        raise BcpilotError(f"dagger --base {base}: no such checkpoint")
    warm = settings.warm_start_epochs
    if warm is not None and base is not None:
        raise BcpilotError("dagger: warm_start_epochs with a base policy: every round already "
                           "fine-tunes the base; use one or the other")  # fmt: skip
    schedule = None if warm is None else warm_schedule(train_config, epochs, warm)
    if schedule is not None and settings.warm_start_lr is not None:
        schedule = lambda _r: settings.warm_start_lr  # noqa: E731 - every warm round alike
    train_kw = dict(preprocess_config=preprocess_config, train_config=train_config, seed=seed,
                    epochs=epochs, base_policy=base, finetune_args=tuple(finetune_args),
                    fresh=fresh)  # fmt: skip
    with open(out_dir / "dagger.log", "a") as lf:  # a resumed loop adds to its log
        if base is None:
            policy = dataset_and_train(tlogs, out_dir / "round0", log_file=lf, **train_kw)
        else:
            policy = base
        rounds.append({"round": 0, "tlogs": list(tlogs), "policy": str(policy), "flights": []})
        for r in range(1, settings.rounds + 1):
            rd = out_dir / f"round{r}"
            specs = round_specs(settings, evaluate.pilot_arg(str(policy)), task, rd,
                                aircraft=aircraft, seed0=flight_seed + 100 * r,
                                bridge_config=bridge_config)  # fmt: skip
            runs = fly_round(specs, rd / "flights.json", workers=workers,
                             desc=f"dagger round {r}", progress=progress, executor=executor,
                             fresh=fresh)  # fmt: skip
            new = [r_["tlog"] for r_ in runs if r_["tlog"] and Path(r_["tlog"]).is_file()]
            if not new:
                raise BcpilotError(f"dagger round {r}: no flight left a tlog")
            tlogs += new
            if schedule is None:
                policy = dataset_and_train(tlogs, rd, log_file=lf, **train_kw)
            else:
                policy = dataset_and_train(tlogs, rd, log_file=lf, init=policy,
                                           lr=schedule(r), **{**train_kw, "epochs": warm})  # fmt: skip
            rounds.append({
                "round": r, "tlogs": list(tlogs), "policy": str(policy),
                "flights": [{k: f.get(k) for k in FLIGHT_KEYS} for f in runs],
            })  # fmt: skip
            log.info("dagger round %d: %d/%d flights completed; %d logs aggregated", r,
                     sum(f["completed"] for f in runs), len(runs), len(tlogs))  # fmt: skip
        selection = None
        if settings.select_candidates > 1:
            last = out_dir / f"round{settings.rounds}"
            policy, selection = select_by_flights(
                last / "dataset.npz", policy, out_dir / "select", settings, aircraft=aircraft,
                task=task, train_config=train_config, seed=seed,
                flight_seed=flight_seed + 100 * (settings.rounds + 1), epochs=epochs,
                bridge_config=bridge_config, workers=workers, progress=progress, log_file=lf,
                base_policy=base, finetune_args=tuple(finetune_args), executor=executor,
            )  # fmt: skip
    final = out_dir / "policy.pt"
    for src, dst in ((policy, final), (policy_path_for(policy), policy_path_for(final))):
        if dst.is_file() and file_sha(dst) == file_sha(src):
            continue  # a rerun that kept every round leaves the file as it was
        tmp = dst.with_name(f".{dst.name}.tmp")
        shutil.copyfile(src, tmp)
        tmp.replace(dst)
    record = {"settings": to_dict(settings), "rounds": rounds, "selection": selection,
              "policy": str(final),
              "train_config": train_config, "preprocess_config": preprocess_config, "seed": seed}  # fmt: skip
    if base is not None:
        record["base_policy"] = str(base)
        record["finetune_args"] = list(finetune_args)
    write_json_atomic(out_dir / "dagger.json", record)
    return record


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("demos", nargs="+", help="expert demonstration tlogs (round 0's data)")
    p.add_argument(
        "--out-dir", required=True, help="output folder (round<r>/, policy.pt, dagger.json)"
    )
    p.add_argument("--rounds", type=int, default=2, help="DAgger rounds after BC (default 2)")
    p.add_argument("--flights", type=int, default=2, help="policy flights per round (default 2)")
    p.add_argument("--laps", type=int, default=3, help="laps per flight (default 3)")
    p.add_argument("--task", default="task1", help="task the policy flies (default task1)")
    p.add_argument("--track", default=None,
                   help="what the rounds' flights fly instead of --task: a task or track file; "
                        "a random_turns track file is drawn anew for each flight (its seed: "
                        "the flight's), e.g. configs/tracks/train_random_turns.yaml")  # fmt: skip
    p.add_argument("--waypoints", type=int, default=None,
                   help="waypoints per flight instead of --laps (an open --track)")  # fmt: skip
    p.add_argument("--track-flights", type=int, default=None, metavar="N",
                   help="with --track: only the last N of each round's flights fly it, the "
                        "others fly --task (--laps laps; --waypoints is the track flights'); "
                        "default all of them")  # fmt: skip
    p.add_argument("--warm-start-epochs", type=int, default=None, metavar="E",
                   help="warm-started rounds: round r >= 1 trains E epochs from round r - 1's "
                        "policy, the learning-rate schedule going on from the rounds before "
                        "(default: every round from scratch)")  # fmt: skip
    p.add_argument("--warm-start-lr", type=float, default=None, metavar="LR",
                   help="with --warm-start-epochs: every warm round's learning rate starts at "
                        "LR (default: the schedule gone on from the rounds before)")  # fmt: skip
    p.add_argument("--aircraft", default="f16", help="aircraft (default f16)")
    p.add_argument("--config", default="configs/train/paper.yaml", help="training config")
    p.add_argument("--preprocess-config", default="configs/train/preprocess.yaml",
                   help="dataset config (labels are always auto)")  # fmt: skip
    p.add_argument("--bridge-config", default=evaluate.EVAL_BRIDGE_CONFIG,
                   help="bridge config of the policy's flights")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    p.add_argument("--flight-seed", type=int, default=30000,
                   help="round r flight f uses bridge seed FLIGHT_SEED + 100 r + f (default 30000)")  # fmt: skip
    p.add_argument("--epochs", type=int, default=None, help="override the training epochs")
    p.add_argument("--select-candidates", type=int, default=1,
                   help="networks trained on the last round's data (seeds SEED + 1000 c); "
                        "more than 1: keep the best in closed-loop flights (default 1)")  # fmt: skip
    p.add_argument("--select-flights", type=int, default=2,
                   help="flights of the task per candidate, the same seeds for each: bridge "
                        "seeds FLIGHT_SEED + 100 (ROUNDS + 1) + f (default 2)")  # fmt: skip
    p.add_argument("--shadow", default="expert", metavar="SPEC",
                   help="the shadow pilot whose answers label the rounds' flights (companion "
                        "--shadow: expert, expert:no-tremor, expert:decision; default expert)")  # fmt: skip
    p.add_argument("--workers", type=int, default=None, help="parallel flights (default: cores)")
    add_executor_arguments(p)
    p.add_argument("--base", metavar="BASE.pt",
                   help="DAgger on a new aircraft from a pretrained policy: round 0 is BASE "
                        "itself, every round fine-tunes BASE on the aggregate (DEMOS are the new "
                        "aircraft's; give --aircraft, whose expert is the shadow)")  # fmt: skip
    p.add_argument("--finetune-args", default="", metavar="'ARGS'",
                   help="with --base: fine-tuning levers passed to every round's `training "
                        "finetune`, e.g. '--replay f16.npz --replay-fraction 0.3'")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    try:
        settings = DaggerSettings(rounds=args.rounds, flights_per_round=args.flights,
                                  laps_per_flight=args.laps, shadow=args.shadow,
                                  select_candidates=args.select_candidates,
                                  select_flights=args.select_flights, track=args.track,
                                  waypoints_per_flight=args.waypoints,
                                  track_flights=args.track_flights,
                                  warm_start_epochs=args.warm_start_epochs,
                                  warm_start_lr=args.warm_start_lr)  # fmt: skip
        rec = run_dagger(
            args.demos, Path(args.out_dir), settings, aircraft=args.aircraft, task=args.task,
            preprocess_config=args.preprocess_config, train_config=args.config, seed=args.seed,
            flight_seed=args.flight_seed, epochs=args.epochs, bridge_config=args.bridge_config,
            workers=args.workers, progress=sys.stderr.isatty(), base_policy=args.base,
            finetune_args=shlex.split(args.finetune_args), executor=executor_from_args(args),
        )  # fmt: skip
    except (BcpilotError, ValueError) as exc:
        log.error("%s", exc)
        return 1
    for r in rec["rounds"]:
        fl = r["flights"]
        print(f"round {r['round']}: {len(r['tlogs'])} logs"
              + (f", {sum(bool(f['completed']) for f in fl)}/{len(fl)} policy flights completed" if fl else ""))  # fmt: skip
    sel = rec.get("selection")
    if sel:
        for c in sel["candidates"]:
            fl = c["flights"]
            print(f"candidate {c['candidate']} (seed {c['seed']}): "
                  f"{sum(bool(f['completed']) for f in fl)}/{len(fl)} flights completed"
                  + ("  <- kept" if c["candidate"] == sel["selected"] else ""))  # fmt: skip
    print(f"policy: {rec['policy']}")
    return 0
