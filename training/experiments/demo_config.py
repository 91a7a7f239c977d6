"""Typed config of the end-to-end demonstration (configs/demo/*.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

from common.config import load_config

from .dagger import DaggerSettings
from .executors import ExecutorConfig


@dataclass(frozen=True)
class EvalTaskConfig:
    task: str
    """task1, task2, task3 (configs/tracks/TASK.yaml)."""
    laps: int | None = None
    """Laps per run on a closed track."""
    waypoints: int | None = None
    """Waypoints per run (open track: all of them = one pass)."""


@dataclass(frozen=True)
class TransferFinetuneConfig:
    """Policy A's fine-tuning levers (``training finetune``'s flags; issue 20). All off:
    A is the plain fine-tune of the paper."""

    replay_fraction: float = 0.0
    """Share of each epoch's rows replayed from the source dataset (--replay-fraction)."""
    replay_data: str = "base"
    """The source dataset: ``base`` is the one the base checkpoint learned from (--replay)."""
    anchor_l2sp: float = 0.0
    """L2-SP alpha (--anchor-l2sp)."""
    lr_scale: float = 1.0
    """Learning-rate scale (--lr-scale)."""
    freeze_all_but_last: int | None = None
    """Train only the last K layers (--freeze-all-but-last)."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.replay_fraction < 1.0:
            raise ValueError(f"replay_fraction must be in [0, 1), got {self.replay_fraction}")
        if self.anchor_l2sp < 0 or self.lr_scale <= 0:
            raise ValueError("anchor_l2sp must be >= 0 and lr_scale > 0")
        if self.freeze_all_but_last is not None and self.freeze_all_but_last < 1:
            raise ValueError(f"freeze_all_but_last must be >= 1, got {self.freeze_all_but_last}")

    def args(self) -> list[str]:
        """The ``training finetune`` flags of the levers that are on (none when all are off,
        so the command, and what a resumed run keeps, is the plain fine-tune's)."""
        out: list[str] = []
        if self.replay_fraction > 0:
            out += ["--replay", self.replay_data, "--replay-fraction", repr(self.replay_fraction)]
        if self.anchor_l2sp > 0:
            out += ["--anchor-l2sp", repr(self.anchor_l2sp)]
        if self.lr_scale != 1.0:
            out += ["--lr-scale", repr(self.lr_scale)]
        if self.freeze_all_but_last is not None:
            out += ["--freeze-all-but-last", str(self.freeze_all_but_last)]
        return out


@dataclass(frozen=True)
class TransferConfig:
    enabled: bool = True
    """Run the transfer study (paper section VI)."""
    aircraft: str | tuple[str, ...] = ("f15", "f16_heavy_sluggish")
    """The target FDMs (configs/aircraft/NAME.yaml), each studied on its own and written to
    ``05_transfer/NAME/``; one name is one target (the pre-issue-20 form)."""
    demo_flights: int = 2
    """Expert flights on task 1 with the second FDM (the expert's own practice gains)."""
    demo_laps_per_flight: int = 3
    """Laps per expert flight."""
    epochs: tuple[int, ...] = (5, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100)
    """Checkpoints of policies A (fine-tuned) and B (random init) that are flown."""
    runs: int = 3
    """Seeded runs per checkpoint."""
    max_waypoints: int = 15
    """Waypoints per run at most."""
    seed: int = 2000
    """Seed of the first transfer run (runs use seed, seed+1, ...)."""
    demo_seed: int = 500
    """Seed of the first expert flight on the second FDM."""
    base_recipe: str | None = None
    """Take policy A's base from the reliability study: this recipe's set-0 policy (and the
    recipe's aircraft, demonstration bridge config, dataset and training configs for the
    second FDM's data and for A and B). None: the demo's own policy and configs."""
    finetune: TransferFinetuneConfig = TransferFinetuneConfig()
    """Policy A's fine-tuning levers (replay, L2-SP, learning-rate scale, frozen layers)."""
    dagger: DaggerSettings | None = None
    """DAgger on the target from the base policy (None: off): round 0 is the base itself,
    each round flies the current A on the target with that aircraft's expert as the shadow
    (with the demonstrations' bridge config) and fine-tunes the base on the aggregate with
    the levers above; A's curve is the last round's fine-tune. ``select_candidates`` must be
    1 here (``select_against_zero_shot`` is this study's selection)."""
    dagger_seed: int = 3000
    """Bridge seed of DAgger round r's flight f: dagger_seed + 100 r + f."""
    select_against_zero_shot: bool = False
    """Closed-loop selection against epoch 0: the final A and the base policy fly the same
    ``select_flights`` flights (seeds ``select_seed``...); A is kept only if it flies
    better (``dagger.flight_rank``: completed, then waypoints, then d-bar), else the base is.
    The record names the kept one; ``NAME/final.policy.npz`` is it."""
    select_flights: int = 2
    """Flights per policy in that selection (max_waypoints each)."""
    select_seed: int = 2500
    """Seed of the first selection flight (disjoint from the evaluation runs' seeds)."""
    final_tasks: tuple[EvalTaskConfig, ...] = (
        EvalTaskConfig("task1", laps=9),
        EvalTaskConfig("task2", laps=9),
        EvalTaskConfig("task3", waypoints=10),
    )
    """The tasks the kept final policy flies on the target (issue 20's completion goal:
    tasks 1-3 like the F-16's evaluation); empty: none."""
    final_runs: int = 5
    """Seeded runs per final task."""
    final_seed: int = 2600
    """Seed of the first final-task run (runs use final_seed, final_seed+1, ...)."""

    def __post_init__(self) -> None:
        targets = (self.aircraft,) if isinstance(self.aircraft, str) else tuple(self.aircraft)
        if not targets or len(set(targets)) != len(targets):
            raise ValueError(f"aircraft: one or more distinct names, got {list(targets)}")
        object.__setattr__(self, "aircraft", targets)
        if self.dagger is not None and self.dagger.rounds < 1:
            raise ValueError("dagger.rounds must be >= 1 (0 rounds would leave the base alone)")
        if self.dagger is not None and self.dagger.select_candidates != 1:
            raise ValueError("dagger.select_candidates must be 1 in the transfer study "
                             "(select_against_zero_shot is its selection)")  # fmt: skip
        if self.select_flights < 1:
            raise ValueError(f"select_flights must be >= 1, got {self.select_flights}")
        if self.final_runs < 1:
            raise ValueError(f"final_runs must be >= 1, got {self.final_runs}")
        ranges = {"seed": (self.seed, self.runs), "select_seed": (self.select_seed,
                  self.select_flights if self.select_against_zero_shot else 0),
                  "final_seed": (self.final_seed, self.final_runs if self.final_tasks else 0)}  # fmt: skip
        if self.dagger is not None:
            ranges["dagger_seed"] = (self.dagger_seed, 100 * (self.dagger.rounds + 1))
        spans = sorted((a, a + n, k) for k, (a, n) in ranges.items() if n > 0)
        for (_, hi, k1), (lo, _, k2) in zip(spans, spans[1:], strict=False):
            if lo < hi:
                raise ValueError(f"the seeds of {k1} and {k2} overlap")

    @property
    def targets(self) -> tuple[str, ...]:
        """The target aircraft, in order."""
        return tuple(self.aircraft)


@dataclass(frozen=True)
class DemoConfig:
    aircraft: str = "f16"
    """The demonstrations' and evaluation's aircraft."""
    demo_task: str = "task1"
    """Track of the expert demonstrations."""
    demo_flights: int = 2
    """Expert flights (run in parallel); laps in all = flights x laps per flight."""
    demo_laps_per_flight: int = 3
    """Laps per expert flight (the paper: 6 laps in all)."""
    demo_seed: int = 0
    """Seed of the first expert flight."""
    preprocess_config: str = "configs/train/preprocess.yaml"
    """Dataset/preprocessing config."""
    train_config: str = "configs/train/paper.yaml"
    """Training recipe (the paper's values)."""
    epochs: int | None = None
    """Override the recipe's epochs (quick mode); None keeps the recipe's."""
    eval_tasks: tuple[EvalTaskConfig, ...] = (
        EvalTaskConfig("task1", laps=9),
        EvalTaskConfig("task2", laps=9),
        EvalTaskConfig("task3", waypoints=10),
    )
    """Evaluation tasks and lengths."""
    eval_runs: int = 5
    """Seeded runs per task."""
    eval_seed: int = 1000
    """Seed of the first evaluation run (never used for demonstrations or tuning)."""
    transfer: TransferConfig = TransferConfig()
    """The transfer study."""
    ablation_studies: tuple[str, ...] = ()
    """Run folders of ablation studies (``python -m training study --config
    configs/study/ablation.yaml``, dev seeds) whose tables REPORT.md shows, if they exist."""
    baselines: str | None = None
    """``baselines.json`` of ``python -m baselines.compare`` (the imitation library's BC and
    DAgger beside bcpilot's, one demonstration set) whose table REPORT.md shows, if it exists."""
    study_config: str | None = "configs/study/default.yaml"
    """The reliability study run as the ``study`` stage (configs/study/*.yaml); null skips it."""
    workers: int | None = None
    """Parallel flights (default: the core count)."""
    executor: ExecutorConfig = ExecutorConfig()
    """Where the flights (and the study's trainings) run: local (default) or ray."""


def load_demo_config(path: str) -> DemoConfig:
    return load_config(DemoConfig, path)
