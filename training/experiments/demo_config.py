"""Typed config of the end-to-end demonstration (configs/demo/*.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

from common.config import load_config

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
class TransferConfig:
    enabled: bool = True
    """Run the transfer study (paper section VI)."""
    aircraft: str = "f15"
    """The second FDM (configs/aircraft/NAME.yaml)."""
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
