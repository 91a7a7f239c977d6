"""Typed config of the reliability study (configs/study/*.yaml).

Seeds come in two disjoint ranges, named in the config: ``dev`` (for tuning
anything: expert, recipe, levers) and ``report`` (for the figures; never looked
at while tuning). Demonstration set j of a range uses expert seeds
``demo + 100 j + f`` (flight f), training seed ``train + j``, and every set's
policy flies the same evaluation seeds ``eval + n`` (n < runs_per_task), so sets
are compared on the same starts.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields

from common.config import load_config

from .dagger import CANDIDATE_SEED_STRIDE, DaggerSettings
from .demo_config import EvalTaskConfig
from .executors import ExecutorConfig

#: Expert seeds reserved per demonstration set (flights use demo + 100 j + f, f < 100).
SET_STRIDE = 100


@dataclass(frozen=True)
class SeedRange:
    demo: int
    """First expert seed of set 0 (set j, flight f: demo + 100 j + f)."""
    train: int
    """Training seed of set 0 (set j: train + j): split, initial weights, batches, noise."""
    eval: int
    """First evaluation seed (run n of every set and task: eval + n)."""
    dagger: int | None = None
    """First DAgger flight seed (set j, round r, flight f: dagger + 1000 j + 100 r + f);
    needed when a recipe uses DAgger."""


@dataclass(frozen=True)
class Seeds:
    dev: SeedRange = SeedRange(demo=10000, train=10000, eval=11000, dagger=12000)
    """For tuning: every lever and ablation is judged on these."""
    report: SeedRange = SeedRange(demo=20000, train=20000, eval=21000, dagger=22000)
    """For the figures: never used while tuning."""


@dataclass(frozen=True)
class SamplingSettings:
    """A sampling policy (issue 19; docs/likeness.md): after training, ``python -m training
    export POLICY.pt --stick-noise DEMOS.npz`` attaches AR(1) stick noise fitted to the
    policy's residuals on its set's demonstrations."""

    noise_scale: float | tuple[float, float, float] = 1.0
    """``--noise-scale``: multiply the fitted noise's sigma, on every axis or per axis
    (aileron, elevator, rudder)."""
    offset: bool = False
    """``--noise-offset``: add the policy's mean residual to every frame."""
    noise_state: bool = False
    """``--noise-state``: size the noise by the state (fitted by likelihood to the same
    residuals) instead of one size per axis."""
    member_per_segment: bool = False
    """``--member-per-segment``: fly one ensemble member, drawn again at each waypoint."""
    noise: bool = True
    """Attach the stick noise (``--stick-noise``); false for a row that only varies the
    member or the delay."""
    delay_range_s: tuple[float, float] | None = None
    """``--delay-range LO HI``: the network sees the state of a delay drawn every frame in
    this range, s (it must contain the trained perception delay)."""
    hand_lag_s: float | None = None
    """``--hand-lag S``: fly the network's answer through the expert's first-order hand lag
    of S seconds, before the noise."""

    def __post_init__(self) -> None:
        if not all(v >= 0 and v == v for v in self.noise_scales):
            raise ValueError(f"noise_scale must be >= 0, got {self.noise_scale}")
        if self.delay_range_s is not None:
            lo, hi = self.delay_range_s
            if not 0 <= lo <= hi:
                raise ValueError(f"delay_range_s must be [lo, hi] with 0 <= lo <= hi, got "
                                 f"{self.delay_range_s}")  # fmt: skip
        if self.hand_lag_s is not None and not 0 < self.hand_lag_s <= 2:
            raise ValueError(f"hand_lag_s must be in (0, 2] s, got {self.hand_lag_s}")
        if not (self.noise or self.member_per_segment or self.delay_range_s is not None
                or self.hand_lag_s is not None):  # fmt: skip
            raise ValueError(
                "sampling with noise: false needs member_per_segment, delay_range_s or hand_lag_s"
            )
        if not self.noise and (self.offset or self.noise_state or self.noise_scale != 1.0):
            raise ValueError("offset, noise_state and noise_scale need noise: true")

    @property
    def noise_scales(self) -> tuple[float, ...]:
        """The scale as ``--noise-scale`` takes it: one value, or one per axis."""
        return (
            tuple(self.noise_scale) if isinstance(self.noise_scale, tuple) else (self.noise_scale,)
        )


SHARED_EXEMPT = ("name", "sampling", "policy_of")
"""The fields in which a ``policy_of`` row may differ from the recipe it shares."""


@dataclass(frozen=True)
class Recipe:
    """How one demonstration set becomes a policy: the documented record -> dataset ->
    train commands with these configs."""

    name: str
    """Row name (also the folder name: letters, digits, '-', '_')."""
    train_config: str = "configs/train/paper.yaml"
    """``python -m training train --config``."""
    preprocess_config: str = "configs/train/preprocess.yaml"
    """``python -m training dataset --config``."""
    demo_bridge_config: str | None = "configs/bridge/eval.yaml"
    """Bridge config of the expert's demonstration flights (``python -m sim_bridge --config``)."""
    demo_companion_config: str | None = None
    """Companion config of the demonstration flights (``python -m companion --config``)."""
    epochs: int | None = None
    """Override the training config's epochs (quick mode); None keeps them."""
    demo_flights: int | None = None
    """Override the study's expert flights per set (more demonstrations: the data-budget row)."""
    demo_laps_per_flight: int | None = None
    """Override the study's laps per expert flight (6 x 1 lap: six starts in the same budget)."""
    aircraft: str | None = None
    """Override the study's aircraft for this row's demonstrations, DAgger flights and
    evaluation (e.g. f16_shaped: the F-16 with stick shaping; the expert flies it with its
    practice file configs/companion/expert_<aircraft>.yaml)."""
    train_aircraft: str | None = None
    """Fly this row's demonstrations and DAgger flights on this aircraft instead, and
    evaluate on the study's (or ``aircraft``): e.g. f16_randomised, dynamics randomisation
    (configs/aircraft/f16_randomised.yaml: every flight its own variant of the F-16)."""
    dagger: DaggerSettings | None = None
    """Train with DAgger (``python -m training dagger``) instead of plain BC."""
    sampling: SamplingSettings | None = None
    """Fly a sampling policy: stick noise attached by ``training export`` after training."""
    policy_of: str | None = None
    """Share recipe NAME's training: fly NAME's trained checkpoint of each set, exported with
    this row's ``sampling``, instead of training the same policy again (a row that differs
    from NAME only in how its policy file samples). Every other field must equal NAME's."""

    def __post_init__(self) -> None:
        if not re.fullmatch(r"[A-Za-z0-9_-]+", self.name):
            raise ValueError(f"recipe name {self.name!r}: use letters, digits, '-' and '_'")
        if self.policy_of is not None and self.sampling is None:
            raise ValueError(f"recipe {self.name!r}: policy_of without sampling would fly "
                             f"{self.policy_of!r}'s very policy; give its sampling")  # fmt: skip

    @property
    def demo_key(self) -> str:
        """Recipes with the same demonstration settings share their expert flights."""
        parts = [self.demo_bridge_config or "none", self.demo_companion_config or "none"]
        key = "__".join(re.sub(r"[^A-Za-z0-9]+", "-", p.removesuffix(".yaml")) for p in parts)
        key += f"__{self.demo_flights}flights" if self.demo_flights else ""
        key += f"__{self.demo_laps_per_flight}laps" if self.demo_laps_per_flight else ""
        flown = self.train_aircraft or self.aircraft
        return key + (f"__{flown}" if flown else "")


@dataclass(frozen=True)
class StudyConfig:
    aircraft: str = "f16"
    """Aircraft of the demonstrations and the evaluation."""
    demo_task: str = "task1"
    """Track of the demonstrations."""
    demo_flights: int = 2
    """Expert flights per demonstration set."""
    demo_laps_per_flight: int = 3
    """Laps per expert flight (2 x 3 = the paper's six laps)."""
    sets: int = 5
    """K: independent demonstration sets."""
    runs_per_task: int = 4
    """N: evaluation seeds per set and task."""
    eval_tasks: tuple[EvalTaskConfig, ...] = (
        EvalTaskConfig("task1", laps=9),
        EvalTaskConfig("task2", laps=9),
        EvalTaskConfig("task3", waypoints=10),
    )
    """Evaluation tasks and lengths."""
    seeds: Seeds = Seeds()
    """The dev and report seed ranges (disjoint)."""
    seed_range: str = "report"
    """Which range this study uses: report (figures) or dev (tuning)."""
    recipes: tuple[Recipe, ...] = (Recipe("paper"),)
    """Rows of the study (an ablation has several)."""
    expert_row: bool = True
    """Fly the synthetic expert on the study's evaluation flights too (same tasks, seeds and
    starts) for the "flies like its pilot" section (``fidelity``); false skips it."""
    workers: int | None = None
    """Parallel flights and trainings (default: the core count; with Ray, the jobs in
    flight at once: default all, as the cluster's CPUs allow)."""
    executor: ExecutorConfig = ExecutorConfig()
    """Where the flights and trainings run: local (default) or ray (docs/cluster.md)."""

    def __post_init__(self) -> None:
        if self.seed_range not in ("dev", "report"):
            raise ValueError(f"seed_range must be dev or report, got {self.seed_range!r}")
        for name in ("demo_flights", "demo_laps_per_flight", "sets", "runs_per_task"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        for n in [self.demo_flights] + [r.demo_flights or 0 for r in self.recipes]:
            if n > SET_STRIDE:
                raise ValueError(f"demo_flights must be <= {SET_STRIDE}, got {n}")
        if not self.recipes:
            raise ValueError("recipes: at least one recipe is needed")
        names = [r.name for r in self.recipes]
        if len(set(names)) != len(names):
            raise ValueError(f"recipes: names must be unique, got {names}")
        by_name = {r.name: r for r in self.recipes}
        for rc in self.recipes:
            if rc.policy_of is None:
                continue
            src = by_name.get(rc.policy_of)
            if src is None or src.policy_of is not None:
                raise ValueError(f"recipe {rc.name!r}: policy_of {rc.policy_of!r} must name a "
                                 "recipe of this study that trains its own policy")  # fmt: skip
            differ = [f.name for f in fields(Recipe) if f.name not in SHARED_EXEMPT
                      and getattr(rc, f.name) != getattr(src, f.name)]  # fmt: skip
            if differ:
                raise ValueError(f"recipe {rc.name!r} shares {src.name!r}'s training but differs "
                                 f"from it in {differ}; set them as {src.name!r} has them")  # fmt: skip
        for rc in self.recipes:
            for which in ("dev", "report"):
                if rc.dagger is not None and getattr(self.seeds, which).dagger is None:
                    raise ValueError(f"recipe {rc.name!r} uses DAgger: seeds.{which}.dagger "
                                     "(its first flight seed) is needed")  # fmt: skip
        overlap = seeds_used(self, "dev") & seeds_used(self, "report")
        if overlap:
            raise ValueError(
                f"seeds: the dev and report ranges overlap ({len(overlap)} seeds, e.g. "
                f"{sorted(overlap)[:3]}); move one range"
            )

    @property
    def range(self) -> SeedRange:
        return getattr(self.seeds, self.seed_range)

    def demo_seed0(self, set_index: int) -> int:
        return self.range.demo + SET_STRIDE * set_index

    def train_seed(self, set_index: int) -> int:
        return self.range.train + set_index

    def flights_of(self, recipe: Recipe) -> int:
        return recipe.demo_flights or self.demo_flights

    def laps_of(self, recipe: Recipe) -> int:
        return recipe.demo_laps_per_flight or self.demo_laps_per_flight

    def aircraft_of(self, recipe: Recipe) -> str:
        """The aircraft a recipe is evaluated on."""
        return recipe.aircraft or self.aircraft

    def trainer_of(self, recipe: Recipe) -> Recipe:
        """The recipe whose training a row flies: itself, or its ``policy_of``."""
        if recipe.policy_of is None:
            return recipe
        return next(r for r in self.recipes if r.name == recipe.policy_of)

    def train_aircraft_of(self, recipe: Recipe) -> str:
        """The aircraft a recipe's demonstrations and DAgger flights fly."""
        return recipe.train_aircraft or self.aircraft_of(recipe)

    def dagger_seed0(self, set_index: int) -> int:
        return self.range.dagger + 1000 * set_index

    def eval_seeds(self) -> list[int]:
        return [self.range.eval + n for n in range(self.runs_per_task)]


def seeds_used(cfg: StudyConfig, which: str) -> set[tuple[str, int]]:
    """Every (kind, seed) a range would use; demonstration and evaluation flights share the
    bridge's seed space, training seeds are their own."""
    r: SeedRange = getattr(cfg.seeds, which)
    most = max([cfg.demo_flights] + [rc.demo_flights or 0 for rc in cfg.recipes])
    flights = {("flight", r.demo + SET_STRIDE * j + f) for j in range(cfg.sets)
               for f in range(most)}  # fmt: skip
    flights |= {("flight", r.eval + n) for n in range(cfg.runs_per_task)}
    for rc in cfg.recipes:
        if rc.dagger is not None:
            flights |= {("flight", r.dagger + 1000 * j + 100 * k + f) for j in range(cfg.sets)
                        for k in range(1, rc.dagger.rounds + 1)
                        for f in range(rc.dagger.flights_per_round)}  # fmt: skip
            if rc.dagger.select_candidates > 1:  # the selection's flights, after the rounds
                k = rc.dagger.rounds + 1
                flights |= {("flight", r.dagger + 1000 * j + 100 * k + f) for j in range(cfg.sets)
                            for f in range(rc.dagger.select_flights)}  # fmt: skip
    trains = {("train", r.train + j) for j in range(cfg.sets)}
    for rc in cfg.recipes:
        if rc.dagger is not None:
            trains |= {("train", r.train + j + CANDIDATE_SEED_STRIDE * c) for j in range(cfg.sets)
                       for c in range(1, rc.dagger.select_candidates)}  # fmt: skip
    return flights | trains


def task_label(t: dict) -> str:
    """``task1, 9 laps`` / ``task3, 10 waypoints`` from an EvalTaskConfig as a dict."""
    if t.get("laps"):
        return f"{t['task']}, {t['laps']} lap{'s' if t['laps'] != 1 else ''}"
    return f"{t['task']}, {t['waypoints']} waypoints"


def load_study_config(path: str, overrides: dict | None = None) -> StudyConfig:
    return load_config(StudyConfig, path, overrides)
