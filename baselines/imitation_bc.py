"""``python -m baselines.imitation_bc {bc,dagger} DATA.npz|LOGS... --out P.policy.npz``

HumanCompatibleAI's ``imitation`` (1.0.1) on bcpilot's demonstrations, exported to
bcpilot's policy file, so the companion flies it (``--pilot bc:P.policy.npz``) and
``python -m training eval`` scores it like our own policies. Runs in ``.venv-baselines``
(``make baselines``: imitation pins gymnasium ~0.29 and stable-baselines3 ~2.2.1).

    DATA.npz (python -m training dataset) or tlogs -> raw rows, one trajectory per flight
        (training.minari_io.episodes_from_rows: the Minari export's episodes)
    bc      imitation.algorithms.bc.BC, imitation's own recipe (``Recipe``)
    dagger  imitation.algorithms.dagger.SimpleDAggerTrainer: round 0's data are the
            demonstrations plus rollouts; bcpilot's expert (companion's ExpertPilot,
            ``baselines.expert_policy``) labels every state, bcpilot/Waypoints-v0 in
            process flies them; the BC learner flies a share 1 - beta of the steps
    export  the SB3 policy's deterministic action (its Gaussian's mean, clipped to
            [-1, 1]) -> P.policy.npz (``baselines.sb3_export``)

Writes P.policy.npz, P.sb3.pt (the SB3 policy, ``policy.save``; ``load_sb3`` reads it),
P.train.json (recipe, data, wall times, per-round counts) and P.imitation/ (imitation's
CSV log). Every file is written whole or not at all.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import logging
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import datasets
import gymnasium as gym
import imitation
import numpy as np
import stable_baselines3
import torch
from imitation.algorithms import bc as imitation_bc
from imitation.algorithms import dagger as imitation_dagger
from imitation.data import rollout, types
from imitation.util import logger as imitation_logger
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv

from common.errors import BcpilotError
from common.jsonio import write_json_atomic
from common.policy_file import load_policy_file
from common.trackfile import load_track
from envs import ENV_ID
from envs.spaces import action_space, observation_space
from envs.tasks import track_file
from training.datafile import load_dataset
from training.minari_io import episodes_from_rows

from .expert_policy import ExpertPolicy
from .sb3_export import export_policy

log = logging.getLogger("baselines.imitation_bc")


@dataclass(frozen=True)
class Recipe:
    """imitation's own recipe: ``python -m imitation.scripts.train_imitation bc|dagger``
    (its ``bc`` ingredient and commands) on ``imitation.algorithms.bc.BC``'s defaults."""

    batch_size: int = 32
    """Samples per gradient step (the bc ingredient's ``batch_size``)."""
    lr: float = 4e-4
    """Adam learning rate (the bc ingredient's ``optimizer_kwargs``)."""
    l2_weight: float = 3e-5
    """L2 penalty on the weights (the bc ingredient)."""
    ent_weight: float = 1e-3
    """Entropy bonus weight on the Gaussian policy (``BC``'s default)."""
    bc_batches: int = 50_000
    """Gradient steps of ``bc`` (``train_imitation bc`` when neither epochs nor batches
    are given)."""
    dagger_epochs_per_round: int = 4
    """Passes over the aggregated data after each DAgger round (``train_imitation dagger``)."""
    dagger_min_episodes: int = 3
    """Episodes collected per DAgger round, at least (``SimpleDAggerTrainer.train``)."""
    dagger_min_timesteps: int = 500
    """Steps collected per DAgger round, at least (``SimpleDAggerTrainer.train``)."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if not getattr(self, f.name) > 0:
                raise BcpilotError(f"recipe: {f.name} must be > 0, got {getattr(self, f.name)}")


# ---------------------------------------------------------------------------
# Demonstrations: bcpilot rows -> imitation trajectories
# ---------------------------------------------------------------------------


def load_rows(sources: list[str]) -> tuple[dict, dict, dict]:
    """(columns, meta, provenance) of a built dataset (.npz) or of tlogs built the way
    ``python -m training dataset`` builds them."""
    if len(sources) == 1 and sources[0].endswith(".npz"):
        ds = load_dataset(sources[0])
        digest = hashlib.sha256(Path(sources[0]).read_bytes()).hexdigest()
        return ds.columns, ds.meta, {"dataset": sources[0], "sha256": digest}
    if any(s.endswith(".npz") for s in sources):
        raise BcpilotError(f"give one dataset .npz or any number of tlogs, not {sources}")
    from training.config import load_dataset_config
    from training.dataset import DEFAULT_CONFIG, build_dataset

    config = DEFAULT_CONFIG if Path(DEFAULT_CONFIG).is_file() else None
    columns, meta = build_dataset(sources, load_dataset_config(config), progress=False)
    return columns, meta, {"tlogs": [{"path": s["path"], "sha256": s["sha256"]}
                                     for s in meta["sources"]]}  # fmt: skip


def trajectories(columns: dict, meta: dict) -> list[types.TrajectoryWithRew]:
    """One trajectory per flight of the raw (unmirrored) rows, observations as the
    environment gives them (float32, clipped to its bounds), with its reward."""
    out = []
    for ep in episodes_from_rows(columns, meta):
        out.append(types.TrajectoryWithRew(
            obs=ep["observations"], acts=ep["actions"], infos=None,
            terminal=bool(ep["terminations"][-1]), rews=ep["rewards"].astype(np.float32),
        ))  # fmt: skip
    if not out:
        raise BcpilotError("the demonstrations hold no flight with a step (two rows or more)")
    return out


# ---------------------------------------------------------------------------
# The algorithms
# ---------------------------------------------------------------------------


def make_bc(recipe: Recipe, demos, *, rng: np.random.Generator, log_dir: Path) -> imitation_bc.BC:
    """imitation's BC with its default policy (FeedForward32Policy: 32, 32, tanh)."""
    return imitation_bc.BC(
        observation_space=observation_space(),
        action_space=action_space(),
        rng=rng,
        demonstrations=demos,
        batch_size=recipe.batch_size,
        optimizer_kwargs={"lr": recipe.lr},
        ent_weight=recipe.ent_weight,
        l2_weight=recipe.l2_weight,
        custom_logger=imitation_logger.configure(str(log_dir), format_strs=["csv"]),
        device="cpu",
    )


def train_bc(recipe: Recipe, demos, *, seed: int, log_dir: Path, epochs: int | None = None):
    """(policy, info): BC on the demonstrations for ``recipe.bc_batches`` steps (or
    ``epochs`` passes over them)."""
    trainer = make_bc(recipe, demos, rng=np.random.default_rng(seed), log_dir=log_dir)
    length = {"n_epochs": epochs} if epochs else {"n_batches": recipe.bc_batches}
    t0, c0 = time.perf_counter(), time.process_time()
    trainer.train(**length, progress_bar=sys.stderr.isatty())
    return trainer.policy, {"train_wall_s": time.perf_counter() - t0,
                            "train_cpu_s": time.process_time() - c0, **length}  # fmt: skip


def dagger_env(
    task: str, aircraft: str, bridge_config: str, laps: int, max_steps: int | None = None
) -> DummyVecEnv:
    """One in-process bcpilot/Waypoints-v0, limited as an evaluation flight is (2.5 x the
    time along the legs at 250 m/s) unless ``max_steps`` is given."""
    if max_steps is None:
        track, _ = load_track(track_file(task))
        legs = np.resize(track.leg_lengths_m()[: track.n_waypoints], laps * track.n_waypoints)
        max_steps = int(math.ceil(2.5 * legs.sum() / 250.0 / 0.1))

    def make() -> gym.Env:
        return gym.make(ENV_ID, task=task, aircraft=aircraft, backend="inprocess",
                        bridge_config=bridge_config, laps=laps, max_steps=max_steps)  # fmt: skip

    return DummyVecEnv([make])


def train_dagger(
    recipe: Recipe, demos, *, rounds: int, beta_rampdown_rounds: int, venv: DummyVecEnv,
    aircraft: str, seed: int, log_dir: Path,
):  # fmt: skip
    """(policy, info): ``rounds`` rounds of SimpleDAggerTrainer.train's loop (collect with
    beta = LinearBetaSchedule(beta_rampdown_rounds), aggregate, retrain), counted in rounds
    rather than timesteps."""
    if not sys.stderr.isatty():  # imitation saves each round with Hugging Face datasets
        datasets.disable_progress_bars()
    rng = np.random.default_rng(seed)
    venv.seed(seed)
    expert = ExpertPolicy(venv, aircraft=aircraft, seed=seed)
    learner = make_bc(recipe, None, rng=rng, log_dir=log_dir)
    per_round = []
    t0, c0 = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory(prefix="dagger-", dir=log_dir) as scratch:
        trainer = imitation_dagger.SimpleDAggerTrainer(
            venv=venv, scratch_dir=scratch, expert_policy=expert, rng=rng,
            expert_trajs=demos, bc_trainer=learner, custom_logger=learner.logger,
            beta_schedule=imitation_dagger.LinearBetaSchedule(beta_rampdown_rounds),
        )  # fmt: skip
        for r in range(rounds):
            collector = trainer.create_trajectory_collector()
            until = rollout.make_sample_until(
                min_timesteps=max(recipe.dagger_min_timesteps, trainer.batch_size),
                min_episodes=recipe.dagger_min_episodes,
            )
            t_fly = time.perf_counter()
            trajs = rollout.generate_trajectories(policy=expert, venv=collector, sample_until=until,
                                                  deterministic_policy=True, rng=collector.rng)  # fmt: skip
            t_train = time.perf_counter()
            trainer.extend_and_update({"n_epochs": recipe.dagger_epochs_per_round,
                                       "log_rollouts_venv": None,
                                       "progress_bar": sys.stderr.isatty()})  # fmt: skip
            last = [t.infos[-1] for t in trajs if t.infos is not None and len(t.infos)]
            per_round.append({
                "round": r, "beta": collector.beta, "episodes": len(trajs),
                "steps": int(sum(len(t) for t in trajs)),
                "waypoints_passed": [int(i.get("waypoint_k", 0)) for i in last],
                "crashed": sum(1 for i in last if i.get("crash")),
                "fly_wall_s": t_train - t_fly, "train_wall_s": time.perf_counter() - t_train,
            })  # fmt: skip
            log.info("DAgger round %d: beta %.2f, %d episodes, %d steps, waypoints passed %s",
                     r, collector.beta, len(trajs), per_round[-1]["steps"],
                     per_round[-1]["waypoints_passed"])  # fmt: skip
    return learner.policy, {"train_wall_s": time.perf_counter() - t0,
                            "train_cpu_s": time.process_time() - c0, "rounds": per_round}  # fmt: skip


# ---------------------------------------------------------------------------
# Outputs
# ---------------------------------------------------------------------------


def output_paths(out: str) -> dict[str, Path]:
    """P.policy.npz -> its companions P.sb3.pt, P.train.json, P.imitation/."""
    p = Path(out)
    if not p.name.endswith(".npz"):
        raise BcpilotError(
            f"--out {out}: a policy file ends in .npz (e.g. imitation_bc.policy.npz)"
        )
    stem = p.name.removesuffix(".npz").removesuffix(".policy")
    return {"policy": p, "sb3": p.with_name(stem + ".sb3.pt"),
            "result": p.with_name(stem + ".train.json"), "log": p.with_name(stem + ".imitation")}  # fmt: skip


def save_sb3(policy, path: Path) -> None:
    """SB3's own save (``policy.save``), through a temporary file and a rename."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        policy.save(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a policy is an ordinary file
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def load_sb3(path: str | Path):
    """The SB3 policy ``save_sb3`` wrote, as an ``ActorCriticPolicy``. SB3 2.2's own
    ``load`` predates torch 2.6's ``weights_only`` default and is refused by this torch
    (the file is this program's own, so it is unpickled in full: never load one from
    elsewhere this way), and ``FeedForward32Policy`` (an ActorCriticPolicy with net_arch
    [32, 32]) cannot be rebuilt from its saved arguments, which hold net_arch already."""
    saved = torch.load(path, map_location="cpu", weights_only=False)
    policy = ActorCriticPolicy(**saved["data"])
    policy.load_state_dict(saved["state_dict"])
    return policy


def run(args: argparse.Namespace) -> dict:
    paths = output_paths(args.out)
    if args.batches and args.epochs:
        raise BcpilotError("give --batches or --epochs, not both")
    overrides = {"bc_batches": args.batches, "dagger_epochs_per_round": args.epochs,
                 "dagger_min_episodes": args.min_episodes,
                 "dagger_min_timesteps": args.min_timesteps}  # fmt: skip
    recipe = Recipe(**{k: v for k, v in overrides.items() if v is not None})
    torch.manual_seed(args.seed)  # the policy's initial weights and the batch order
    torch.set_num_threads(1)
    columns, meta, provenance = load_rows(args.data)
    demos = trajectories(columns, meta)
    n_steps = int(sum(len(t) for t in demos))
    log.info("%d demonstration flights, %d transitions", len(demos), n_steps)
    for p in paths.values():
        p.parent.mkdir(parents=True, exist_ok=True)
    paths["log"].mkdir(exist_ok=True)
    if args.algorithm == "bc":
        policy, info = train_bc(recipe, demos, seed=args.seed, log_dir=paths["log"],
                                epochs=args.epochs)  # fmt: skip
    else:
        if args.rounds < 1:
            raise BcpilotError(f"--rounds must be >= 1, got {args.rounds}")
        rampdown = args.beta_rampdown_rounds or args.rounds
        venv = dagger_env(args.task, args.aircraft, args.bridge_config, args.laps, args.max_steps)
        try:
            policy, info = train_dagger(recipe, demos, rounds=args.rounds, venv=venv,
                                        beta_rampdown_rounds=rampdown, aircraft=args.aircraft,
                                        seed=args.seed, log_dir=paths["log"])  # fmt: skip
        finally:
            venv.close()
        info.update(task=args.task, bridge_config=args.bridge_config, laps=args.laps,
                    max_steps=args.max_steps,
                    beta_schedule=f"LinearBetaSchedule({rampdown})")  # fmt: skip
    label = f"imitation {args.algorithm.upper() if args.algorithm == 'bc' else 'DAgger'}"
    result = {
        "algorithm": label, "command": " ".join(["python -m baselines.imitation_bc", *args.argv]),
        "versions": {"imitation": imitation.__version__, "stable_baselines3": stable_baselines3.__version__,
                     "gymnasium": gym.__version__, "torch": torch.__version__},
        "recipe": dataclasses.asdict(recipe), "seed": args.seed, "policy_class": type(policy).__name__,
        "data": {**provenance, "flights": len(demos), "transitions": n_steps},
        **info, "policy": str(paths["policy"]), "sb3_policy": str(paths["sb3"]),
    }  # fmt: skip
    save_sb3(policy, paths["sb3"])
    export_policy(policy, paths["policy"], meta={"trainer": label, "train": result})
    load_policy_file(paths["policy"])  # the companion's loader must accept it
    write_json_atomic(paths["result"], result)
    log.info("%s: trained in %.1f s, policy %s", label, info["train_wall_s"], paths["policy"])
    return result


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines.imitation_bc",
                                description=__doc__.split("\n\n")[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 2)[2])  # fmt: skip
    p.add_argument("algorithm", choices=["bc", "dagger"], help="imitation's BC or DAgger")
    p.add_argument("data", nargs="+", help="a dataset .npz (python -m training dataset) or tlogs")
    p.add_argument("--out", required=True, help="policy file to write (P.policy.npz)")
    p.add_argument("--seed", type=int, default=0, help="torch, BC and DAgger seed (default 0)")
    p.add_argument("--batches", type=int, default=None,
                   help=f"bc: gradient steps (default imitation's {Recipe.bc_batches})")  # fmt: skip
    p.add_argument("--epochs", type=int, default=None,
                   help="bc: passes over the data instead of --batches; dagger: passes after "
                   f"each round (default imitation's {Recipe.dagger_epochs_per_round})")  # fmt: skip
    p.add_argument("--rounds", type=int, default=3, help="dagger: rounds (default 3)")
    p.add_argument("--beta-rampdown-rounds", type=int, default=None,
                   help="dagger: LinearBetaSchedule's rounds (default: --rounds, so the learner "
                   "flies a growing share; imitation's own default, 15, assumes more rounds)")  # fmt: skip
    p.add_argument("--task", default="task1", help="dagger: task flown (default task1)")
    p.add_argument("--laps", type=int, default=1, help="dagger: laps per episode (default 1)")
    p.add_argument("--max-steps", type=int, default=None,
                   help="dagger: steps per episode at most (default: 2.5 x the legs' time at 250 m/s)")  # fmt: skip
    p.add_argument("--min-episodes", type=int, default=None,
                   help=f"dagger: episodes per round at least (default {Recipe.dagger_min_episodes})")  # fmt: skip
    p.add_argument("--min-timesteps", type=int, default=None,
                   help=f"dagger: steps per round at least (default {Recipe.dagger_min_timesteps})")  # fmt: skip
    p.add_argument("--aircraft", default="f16", help="dagger: aircraft and expert (default f16)")
    p.add_argument("--bridge-config", default="configs/bridge/bcpilot_demonstrations.yaml",
                   help="dagger: the environment's bridge config (default: the bcpilot "
                   "demonstrations': wide starts and surface pulses)")  # fmt: skip
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )
    try:
        run(args)
    except (BcpilotError, ValueError, OSError) as exc:
        log.error("%s", exc)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
