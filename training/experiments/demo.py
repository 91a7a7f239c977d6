"""``python -m training demo``: the whole paper on this machine, one command.

Stages (each writes into one run folder and can be re-run alone from the
previous stage's files with ``--stages``):

    demos     expert demonstrations on task 1, recorded as tlogs over real MAVLink
    dataset   tlogs -> dataset (``python -m training dataset``)
    train     behaviour cloning with the paper's recipe (``python -m training train``)
    eval      the policy on tasks 1, 2, 3 over seeded runs (bridge + companion processes)
    study     reliability over K demonstration sets x N seeds (``python -m training study``)
    transfer  second FDM: expert data, policy A (fine-tuned) and B (random init) vs epochs
    report    REPORT.md (led by the study's table) + PNG figures beside the paper's numbers

``--quick`` runs the same pipeline with the counts of configs/demo/quick.yaml.

A re-run keeps the work whose inputs did not change (the same flight specs, the same
commands, the same files read; ``kept``), so an interrupted demo resumes where it
stopped; ``--fresh`` redoes everything. The report is always written again.
"""

from __future__ import annotations

import argparse
import logging
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from common.config import to_dict
from common.errors import BcpilotError
from common.jsonio import read_json, write_json_atomic
from common.trackfile import load_track
from flightmath.metrics import leave_one_out_deviation

from . import evaluate, scoring, transfer
from .demo_config import DemoConfig, load_demo_config
from .executors import add_executor_arguments, executor_from_args
from .kept import file_sha, fly_kept, json_kept, key, step_kept

log = logging.getLogger("training.experiments.demo")
STAGES = ("demos", "dataset", "train", "eval", "study", "transfer", "report")
FULL_CONFIG = "configs/demo/full.yaml"
QUICK_CONFIG = "configs/demo/quick.yaml"


class RunDir:
    """The run folder's layout."""

    def __init__(self, root: Path, *, fresh: bool = False) -> None:
        self.root = root
        self.fresh = fresh
        """``--fresh``: ignore the work already in the folder."""
        self.demos = root / "01_demos"
        self.dataset = root / "02_dataset" / "dataset.npz"
        self.policy = root / "03_policy" / "policy.pt"
        self.eval = root / "04_eval"
        self.transfer = root / "05_transfer"
        self.study = root / "06_study"
        self.report = root / "REPORT.md"
        self.figures = root / "figures"
        self.timings = root / "timings.json"
        self.config = root / "demo_config.json"


def python_m(*args: str) -> list[str]:
    return [sys.executable, "-m", *args]


def run_cmd(cmd: list[str], what: str) -> None:
    """Run a pipeline command (its progress bars go to the console); fail loudly."""
    log.info("%s: %s", what, " ".join(cmd))
    res = subprocess.run(cmd)
    if res.returncode != 0:
        raise BcpilotError(f"{what} failed with exit code {res.returncode}: {' '.join(cmd)}")


# ---------------------------------------------------------------------------
# Stages
# ---------------------------------------------------------------------------


def stage_demos(cfg: DemoConfig, rd: RunDir) -> None:
    kw = dict(aircraft=cfg.aircraft, task=cfg.demo_task, flights=cfg.demo_flights,
              laps=cfg.demo_laps_per_flight, seed0=cfg.demo_seed, out_dir=rd.demos)  # fmt: skip
    work = key([asdict(s) for s in evaluate.expert_specs(**kw)])
    res = json_kept(
        rd.demos / "demos.json",
        work,
        lambda: evaluate.expert_flights(**kw, workers=cfg.workers, executor=cfg.executor),
        fresh=rd.fresh,
    )
    failed = [r for r in res["runs"] if not r["completed"]]
    if failed:
        (rd.demos / "demos.json").unlink()  # not a set to learn from: flown again next time
        raise BcpilotError(
            f"{len(failed)} expert demonstration flight(s) failed: "
            + "; ".join(f"{r['name']}: {r.get('failure')}" for r in failed)
        )


def stage_dataset(cfg: DemoConfig, rd: RunDir) -> None:
    demos = read_json(rd.demos / "demos.json")
    cmd = python_m(
        "training", "dataset", *demos["tlogs"], "--out", str(rd.dataset),
        "--config", cfg.preprocess_config,
    )  # fmt: skip
    step_kept(rd.dataset.with_name("dataset.key.json"), key([cmd, demos.get("key", "")]),
              [rd.dataset], lambda: run_cmd(cmd, "dataset"), fresh=rd.fresh, what="dataset")  # fmt: skip


def stage_train(cfg: DemoConfig, rd: RunDir) -> None:
    cmd = python_m(
        "training", "train", str(rd.dataset), "--config", cfg.train_config, "--out", str(rd.policy)
    )
    if cfg.epochs is not None:
        cmd += ["--epochs", str(cfg.epochs)]
    step_kept(rd.policy.with_name("train.key.json"), key([cmd, file_sha(rd.dataset)]),
              [rd.policy, rd.policy.with_suffix(".policy.npz")], lambda: run_cmd(cmd, "train"),
              fresh=rd.fresh, what="training")  # fmt: skip


def expert_baseline(dataset: Path, demos: dict) -> dict:
    """The expert's own d-bar and each lap's d-bar tau* against the other laps."""
    with np.load(dataset, allow_pickle=False) as z:
        raw = ~z["mirrored"]
        pos, log_id, lap_id = z["position_enu_m"][raw], z["log_id"][raw], z["lap_id"][raw]
    laps_per_log = {i: r["laps"] for i, r in enumerate(demos["runs"])}
    laps = []
    for lg, lp in sorted({(int(a), int(b)) for a, b in zip(log_id, lap_id, strict=True)}):
        if lp < laps_per_log.get(lg, 0):  # complete laps only
            laps.append(pos[(log_id == lg) & (lap_id == lp)])
    loo = leave_one_out_deviation(laps) if len(laps) > 1 else np.zeros(0)
    return {
        "d_bar_m": demos["aggregate"]["d_bar_m"],
        "d_bar_bootstrap_std_m": demos["aggregate"]["d_bar_bootstrap_std_m"],
        "waypoints_passed": demos["aggregate"]["waypoints_passed"],
        "laps": len(laps),
        "lap_vs_laps_d_tau_m": loo.tolist(),
        "lap_vs_laps_mean_m": float(loo.mean()) if loo.size else float("nan"),
        "lap_vs_laps_min_m": float(loo.min()) if loo.size else float("nan"),
        "lap_vs_laps_max_m": float(loo.max()) if loo.size else float("nan"),
    }


def stage_eval(cfg: DemoConfig, rd: RunDir) -> None:
    pilot = evaluate.pilot_arg(str(rd.policy))
    results = {}
    for t in cfg.eval_tasks:
        track, _ = load_track(evaluate.task_path(t.task))
        specs = evaluate.evaluation_specs(
            pilot=pilot, task=t.task, out_dir=rd.eval / t.task, runs=cfg.eval_runs,
            seed0=cfg.eval_seed, aircraft=cfg.aircraft, laps=t.laps,
            waypoints=t.waypoints if t.laps is None else None, prefix=f"{t.task}_",
        )  # fmt: skip
        expert = evaluate.expert_positions(rd.dataset, t.task)
        runs = fly_kept(
            [({}, spec, expert) for spec in specs],
            rd.eval / t.task / "flights.json",
            fresh=rd.fresh,
            workers=cfg.workers,
            desc=f"policy on {t.task}",
            executor=cfg.executor,
        )
        agg = scoring.aggregate(runs, seed=cfg.eval_seed)
        scoring.print_table(f"policy on {t.task} ({cfg.aircraft})", agg, runs)
        results[t.task] = {
            "config": to_dict(t),
            "aggregate": agg,
            "runs": runs,
            "n_waypoints": track.n_waypoints,
        }
    baseline = expert_baseline(rd.dataset, read_json(rd.demos / "demos.json"))
    write_json_atomic(rd.eval / "eval.json", {"tasks": results, "expert": baseline})


def stage_study(cfg: DemoConfig, rd: RunDir) -> None:
    if not cfg.study_config:
        log.info("reliability study disabled in the config")
        return
    from dataclasses import replace

    from .study import STAGES as STUDY_STAGES
    from .study import run_study
    from .study_config import load_study_config

    scfg = load_study_config(cfg.study_config)
    if cfg.workers is not None:
        scfg = replace(scfg, workers=cfg.workers)
    scfg = replace(scfg, executor=cfg.executor)
    run_study(scfg, rd.study, list(STUDY_STAGES),
              f"python -m training study --config {cfg.study_config} --run-dir {rd.study}",
              fresh=rd.fresh)  # fmt: skip


def stage_transfer(cfg: DemoConfig, rd: RunDir) -> None:
    if not cfg.transfer.enabled:
        log.info("transfer study disabled in the config")
        return
    t = cfg.transfer
    kw = dict(base_policy=rd.policy, base_aircraft=cfg.aircraft, train_config=cfg.train_config,
              preprocess_config=cfg.preprocess_config, demo_bridge_config=evaluate.EVAL_BRIDGE_CONFIG,
              recipe=None)  # fmt: skip
    if t.base_recipe:
        from dataclasses import replace

        from .study import StudyDir
        from .study_config import load_study_config

        scfg = load_study_config(cfg.study_config or "")
        rec = next((r for r in scfg.recipes if r.name == t.base_recipe), None)
        if rec is None:
            raise BcpilotError(f"transfer.base_recipe {t.base_recipe!r} is not a recipe of "
                               f"{cfg.study_config} ({[r.name for r in scfg.recipes]})")  # fmt: skip
        if rec.dagger is not None and t.dagger is None:
            log.info("transfer: %s's set-0 policy is the base; A and B train by BC on the "
                     "second FDM's demonstrations (no DAgger there)", rec.name)  # fmt: skip
        t = replace(t, demo_flights=scfg.flights_of(rec), demo_laps_per_flight=scfg.laps_of(rec))
        kw = dict(base_policy=StudyDir(rd.study).checkpoint(rec, 0), base_aircraft=scfg.aircraft_of(rec),
                  train_config=rec.train_config, preprocess_config=rec.preprocess_config,
                  demo_bridge_config=rec.demo_bridge_config, recipe=rec.name)  # fmt: skip
    transfer.run_transfer(t, out_dir=rd.transfer, workers=cfg.workers, executor=cfg.executor,
                          fresh=rd.fresh, **kw)  # fmt: skip


def stage_report(cfg: DemoConfig, rd: RunDir) -> None:
    from . import report

    report.write_report(rd, cfg)


STAGE_FUNCS = {
    "demos": stage_demos,
    "dataset": stage_dataset,
    "train": stage_train,
    "eval": stage_eval,
    "study": stage_study,
    "transfer": stage_transfer,
    "report": stage_report,
}


# ---------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--quick", action="store_true", help=f"small counts ({QUICK_CONFIG}), a few minutes"
    )
    p.add_argument("--config", default=None, help=f"demo config (default {FULL_CONFIG})")
    p.add_argument(
        "--run-dir",
        default=None,
        help="run folder (default runs/demo[-quick]); reused if it exists",
    )
    p.add_argument(
        "--stages",
        default=",".join(STAGES),
        help=f"comma-separated stages to run, in order (default all: {','.join(STAGES)})",
    )
    p.add_argument("--workers", type=int, default=None, help="parallel flights (default: cores)")
    p.add_argument("--fresh", action="store_true",
                   help="redo every stage's work even where the run folder already has it")  # fmt: skip
    add_executor_arguments(p)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    cfg_path = args.config or (QUICK_CONFIG if args.quick else FULL_CONFIG)
    cfg = load_demo_config(cfg_path)
    if args.workers is not None:
        cfg = replace(cfg, workers=args.workers)
    try:
        cfg = replace(cfg, executor=executor_from_args(args, cfg.executor))
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    stages = [s.strip() for s in args.stages.split(",") if s.strip()]
    unknown = [s for s in stages if s not in STAGES]
    if unknown:
        raise SystemExit(f"unknown stage(s) {unknown}; stages are {list(STAGES)}")
    rd = RunDir(Path(args.run_dir or ("runs/demo-quick" if args.quick else "runs/demo")),
                fresh=bool(args.fresh))  # fmt: skip
    rd.root.mkdir(parents=True, exist_ok=True)
    write_json_atomic(rd.config, {"config_file": cfg_path, "config": to_dict(cfg)})
    timings = read_json(rd.timings) if rd.timings.exists() else {}
    t_all = time.monotonic()
    for stage in stages:
        log.info("=== stage %s ===", stage)
        t0 = time.monotonic()
        try:
            STAGE_FUNCS[stage](cfg, rd)
        except BcpilotError as exc:
            log.error("stage %s failed: %s", stage, exc)
            return 1
        timings[stage] = time.monotonic() - t0
        write_json_atomic(rd.timings, timings)
        print(f"[demo] stage {stage:<9} {timings[stage]:7.1f} s", file=sys.stderr)
    total = time.monotonic() - t_all
    print("\nstage timings (wall, s):")
    for s in stages:
        print(f"  {s:<9} {timings[s]:7.1f}")
    print(f"  {'total':<9} {total:7.1f}")
    if "report" in stages:
        from . import report

        report.print_summary(rd)
        print(f"\nreport: {rd.report}")
    return 0
