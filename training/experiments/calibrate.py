"""How far from its pilot is a clone at a given AUC? The likeness figures on known pilots.

``python -m training likeness-calibrate`` flies the synthetic expert as the study's expert row
flies it (a study config's tasks, evaluation seeds and aircraft), then again as *variants*:
the same expert with one part of its practice changed by a known amount (its tremor, its
reaction delay, a gain), each flown with ``--pilot expert@PRACTICE.yaml``
(``companion.policies.make_policy``). Every variant flies the reference's flights at the
seeds ``seed + seed_offset``, so it differs from the reference flights by its practice *and*
by its random draws; a variant with nothing changed (``same_pilot`` in the configs) differs by the draws alone and
measures how far two flights of one pilot are apart. Each variant is then scored against the
reference exactly as a study scores a clone against the expert (``fidelity.task_figures``:
the d-bar ratio, the like-for-like d-bar tau* ratio, the flight-split discriminator and its
cues; the variant's flight of seed ``s + seed_offset`` paired with the reference's of seed
``s``), and the discriminator once more over every task (folds by task and seed).

What it is for: the study's AUC and d-bar tau* ratio have no units. Flying known pilots
gives them a scale, e.g. "a clone at AUC 0.9 is as far from its pilot as the pilot with x %
more tremor", and says how small a change issue 19's goal (AUC <= 0.65) asks the clone to
reach. It measures the figures, not a recipe: nothing here is trained.

Outputs in ``--run-dir``: ``practice/NAME-SHA8.yaml`` (each variant's practice file, named
by its content, so a changed variant is flown again), ``flights.json`` (every flight, kept by
key like a study's), ``calibration.json``, ``CALIBRATION.md`` (a table, and the command that
repeats it) and ``calibration.png`` (the pooled AUC and the d-bar tau* ratio per variant).
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import math
import shlex
import sys
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml

from common.atomic import atomic_write
from common.config import from_dict, load_config, merge, to_dict
from common.errors import BcpilotError, ConfigError
from common.jsonio import write_json_atomic

from . import evaluate, fidelity, likeness
from .executors import add_executor_arguments, executor_from_args
from .kept import fly_kept
from .study_config import load_study_config, seeds_used

log = logging.getLogger("training.experiments.calibrate")
DEFAULT_CONFIG = "configs/likeness/calibration_dev.yaml"
REFERENCE = "expert"


@dataclass(frozen=True)
class Variant:
    """One known pilot: the aircraft's expert practice with these keys replaced."""

    name: str
    """Its name (a folder name: letters, digits, ``._-``)."""
    human: dict = field(default_factory=dict)
    """Keys of the practice's ``human`` block (``reaction_delay_s``, ``tremor``, ...)."""
    practice: dict = field(default_factory=dict)
    """Other top-level practice keys (``k_roll_damp``, ``turn_lead_m``, ...)."""
    note: str = ""
    """What it changes, in words (the table's column)."""

    def __post_init__(self) -> None:
        if not self.name or not all(c.isalnum() or c in "._-" for c in self.name):
            raise ValueError(f"variant name {self.name!r}: use letters, digits and ._-")
        if self.name == REFERENCE:
            raise ValueError(f"variant name {REFERENCE!r} is the reference's")
        if "human" in self.practice:
            raise ValueError(f"variant {self.name}: put human keys under 'human', not 'practice'")


@dataclass(frozen=True)
class CalibrationConfig:
    """configs/likeness/*.yaml."""

    study_config: str
    """The study config whose tasks, evaluation seeds (its ``seed_range``) and aircraft the
    reference flies."""
    seed_offset: int = 500
    """Variants fly seed + this (>= the study's runs_per_task, so no variant flies a
    reference seed)."""
    variants: tuple[Variant, ...] = ()
    workers: int | None = None
    """Parallel flights (None: the study config's)."""

    def __post_init__(self) -> None:
        names = [v.name for v in self.variants]
        if not names:
            raise ValueError("variants: at least one")
        if len(set(names)) != len(names):
            raise ValueError(f"variants: names repeat: {names}")


def practice_files(cfg: CalibrationConfig, aircraft: str, folder: Path) -> dict[str, Path]:
    """Each variant's practice YAML, written under ``folder`` by content (checked by the
    companion's own loader first, so a bad key is refused before any flight)."""
    from companion.pilots.expert import CONFIG_DIR, ExpertConfig  # the practice's own type

    base_file = CONFIG_DIR / f"expert_{aircraft}.yaml"
    base = yaml.safe_load(base_file.read_text())
    out = {}
    for v in cfg.variants:
        data = merge(base, {**v.practice, **({"human": v.human} if v.human else {})})
        from_dict(ExpertConfig, data, source=f"variant {v.name} (on {base_file})")
        text = f"# likeness-calibrate variant {v.name}: {base_file.name} with {to_dict(v)}\n"
        text += yaml.safe_dump(data, sort_keys=False)
        path = folder / f"{v.name}-{hashlib.sha256(text.encode()).hexdigest()[:8]}.yaml"
        if not path.is_file() or path.read_text() != text:
            folder.mkdir(parents=True, exist_ok=True)
            with atomic_write(path, "w") as fh:
                fh.write(text)
        out[v.name] = path
    return out


def flight_items(cfg: CalibrationConfig, study, root: Path, practice: dict[str, Path]) -> list:
    """``(where, spec, None)`` for the reference's flights and every variant's."""
    pilots = {REFERENCE: ("expert", 0)} | {
        n: (f"expert@{p}", cfg.seed_offset) for n, p in practice.items()
    }
    items = []
    for name, (pilot, offset) in pilots.items():
        for t in study.eval_tasks:
            spec = evaluate.evaluation_specs(
                pilot=pilot, task=t.task, out_dir=root / name / t.task, runs=1, seed0=0,
                aircraft=study.aircraft, laps=t.laps,
                waypoints=t.waypoints if t.laps is None else None, prefix=f"{t.task}_",
            )[0]  # fmt: skip
            for n, seed in enumerate(study.eval_seeds()):
                where = {"recipe": name, "task": t.task, "paired_seed": seed}
                items.append(
                    (where, replace(spec, name=f"{t.task}_{n:02d}", seed=seed + offset), None)
                )
    return items


def check_seeds(cfg: CalibrationConfig, study) -> None:
    """The variants' seeds never reach the other seed range (dev and report stay apart) and
    never repeat a reference seed."""
    if cfg.seed_offset < study.runs_per_task:
        raise ConfigError(f"seed_offset {cfg.seed_offset} < runs_per_task {study.runs_per_task}: "
                          "a variant would fly a reference seed")  # fmt: skip
    other = "report" if study.seed_range == "dev" else "dev"
    clash = sorted(s + cfg.seed_offset for s in study.eval_seeds()
                   if ("flight", s + cfg.seed_offset) in seeds_used(study, other))  # fmt: skip
    if clash:
        raise ConfigError(f"seed_offset {cfg.seed_offset}: seeds {clash} are the {other} range's")


def score(cfg: CalibrationConfig, study, flights: list[dict]) -> dict:
    """Every variant against the reference, per task and pooled (module docstring)."""
    tasks = [t.task for t in study.eval_tasks]
    reads = {}
    for f in flights:
        r = fidelity.read_flight(f)
        if r is not None:  # paired with the reference flight of its seed
            r["flight"] = {**f, "seed": f["paired_seed"], "flown_seed": f["seed"]}
            reads.setdefault((f["recipe"], f["task"]), []).append(r)
    out = {}
    for v in cfg.variants:
        # the discriminator's folds and bootstrap seeded by the variant's name, so adding a
        # variant to a config changes no other variant's figures
        n = zlib.crc32(v.name.encode()) % 1000
        per_task, pooled = {}, []
        for t in tasks:
            mine, ref = reads.get((v.name, t), []), reads.get((REFERENCE, t), [])
            fig = fidelity.task_figures(mine, ref, seed=study.range.eval + n)
            runs = [f for f in flights if f["recipe"] == v.name and f["task"] == t]
            per_task[t] = {
                k: fig[k] for k in ("d_bar_ratio", "d_tau_ratio", "discriminator", "cues")
            }
            per_task[t]["completed"] = [sum(bool(f.get("completed")) for f in runs), len(runs)]
            per_task[t]["aileron_roughness"] = [fig["clone"]["aileron_roughness"]["median"],
                                                fig["expert"]["aileron_roughness"]["median"]]  # fmt: skip
            pooled += [(r, 0) for r in mine] + [(r, 1) for r in ref]
        disc = likeness.discriminate([r["windows"] for r, _ in pooled], [c for _, c in pooled],
                                     groups=[(r["flight"]["task"], r["flight"]["seed"]) for r, _ in pooled],
                                     seed=study.range.eval + n)  # fmt: skip
        out[v.name] = {"note": v.note, "human": v.human, "practice": v.practice,
                       "tasks": per_task, "all_tasks": disc}  # fmt: skip
    return out


def _n(x, nd: int = 2) -> str:
    return f"{x:.{nd}f}" if x is not None and math.isfinite(x) else "n/a"


def markdown(result: dict, tasks: list[str], command: str) -> str:
    """CALIBRATION.md: one row per variant."""
    lines = [
        "# The likeness figures on known pilots (`training likeness-calibrate`)", "",
        f"Repeat: `{command}`", "",
        f"The reference: the expert on {result['study_config']}'s tasks and {result['seed_range']} "
        f"evaluation seeds {result['seeds']}; each variant flew the same flights at seed + "
        f"{result['seed_offset']}, scored against the reference as a study scores a clone "
        "(fidelity.task_figures). Tasks in order: " + ", ".join(tasks) + ".", "",
        "| variant | changed | completed | d̄ ratio | d̄τ\\* ratio | AUC per task | AUC pooled (95 % CI) | aileron \\|Δu\\| (variant / reference) |",
        "|---|---|---|---|---|---|---|---|",
    ]  # fmt: skip
    for name, r in result["variants"].items():
        t, a = r["tasks"], r["all_tasks"]
        done = " / ".join("{}/{}".format(*t[k]["completed"]) for k in tasks)
        rough = " / ".join(
            _n(t[k]["aileron_roughness"][0], 3) + " vs " + _n(t[k]["aileron_roughness"][1], 3)
            for k in tasks
        )
        changed = r["note"] or str({**r["practice"], **r["human"]}) or "nothing"
        lines.append(
            f"| {name} | {changed} | {done} "
            f"| {' / '.join(_n(t[k]['d_bar_ratio']) for k in tasks)} "
            f"| {' / '.join(_n(t[k]['d_tau_ratio']) for k in tasks)} "
            f"| {' / '.join(_n(t[k]['discriminator']['auc']) for k in tasks)} "
            f"| {_n(a['auc'])} ({_n(a['auc_ci95'][0])}-{_n(a['auc_ci95'][1])}) | {rough} |"
        )
    return "\n".join(lines) + "\n"


def run_calibration(cfg: CalibrationConfig, root: Path, command: str, *, fresh: bool = False,
                    executor=None) -> dict:  # fmt: skip
    study = load_study_config(cfg.study_config)
    check_seeds(cfg, study)
    root.mkdir(parents=True, exist_ok=True)
    practice = practice_files(cfg, study.aircraft, root / "practice")
    items = flight_items(cfg, study, root, practice)
    log.info("%d flights: the reference and %d variants x %d tasks x %d seeds", len(items),
             len(cfg.variants), len(study.eval_tasks), study.runs_per_task)  # fmt: skip
    flights = fly_kept(items, root / "flights.json", fresh=fresh,
                       workers=cfg.workers or study.workers, desc="calibration flights",
                       executor=executor or study.executor)  # fmt: skip
    tasks = [t.task for t in study.eval_tasks]
    result = {"study_config": cfg.study_config, "seed_range": study.seed_range,
              "seeds": study.eval_seeds(), "seed_offset": cfg.seed_offset,
              "aircraft": study.aircraft, "command": command,
              "practice": {n: str(p) for n, p in practice.items()},
              "variants": score(cfg, study, flights)}  # fmt: skip
    write_json_atomic(root / "calibration.json", result)
    with atomic_write(root / "CALIBRATION.md", "w") as fh:
        fh.write(markdown(result, tasks, command))
    from . import plots  # matplotlib only here

    plots.calibration_plot(root / "calibration.png", result, tasks)
    return result


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--config", default=DEFAULT_CONFIG, help=f"calibration config (default {DEFAULT_CONFIG})"
    )
    p.add_argument("--run-dir", default="runs/likeness-calibration", help="run folder")
    p.add_argument(
        "--workers", type=int, default=None, help="parallel flights (default: the config's)"
    )
    p.add_argument("--fresh", action="store_true", help="fly every flight again")
    add_executor_arguments(p)


def run(args: argparse.Namespace) -> int:
    try:
        cfg = load_config(CalibrationConfig, args.config)
        if args.workers is not None:
            cfg = replace(cfg, workers=args.workers)
        study = load_study_config(cfg.study_config)
        command = "python -m training likeness-calibrate " + shlex.join(sys.argv[2:])
        result = run_calibration(cfg, Path(args.run_dir), command, fresh=args.fresh,
                                 executor=executor_from_args(args, study.executor))  # fmt: skip
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    for name, r in result["variants"].items():
        a = r["all_tasks"]
        log.info("%s: AUC pooled %.2f (%.2f-%.2f)", name, a["auc"], *a["auc_ci95"])
    log.info("wrote %s", Path(args.run_dir) / "CALIBRATION.md")
    return 0
