"""The transfer study (paper section VI; SPEC.md section 7), on each target aircraft.

1. Quantify how the target FDM differs (step responses, ``fdm_compare``).
2. Record expert demonstrations on task 1 with the target FDM (the synthetic
   pilot flies with its own gains for that aircraft: its "practice").
3. Policy A: fine-tune the task-1 policy on them (with the levers of
   ``TransferConfig.finetune``: replay of the source data, L2-SP, a learning-rate
   scale, frozen layers), or with ``dagger`` set, DAgger rounds on the target from
   the base policy (its expert as the shadow; ``dagger.run_dagger`` with
   ``base_policy``), A being the last round's fine-tune; policy B: train from random
   weights on the demonstrations; both keep checkpoints at the configured epochs.
4. Fly A at epoch 0 (the un-tuned policy) and A, B at every saved epoch,
   ``runs`` seeded runs of at most ``max_waypoints`` waypoints each.
5. With ``select_against_zero_shot``: the final A and the base fly the same selection
   flights (other seeds); A is kept only if it flies better. ``final.pt`` is the kept one.

Writes ``NAME/transfer.json`` per target with the curves (d-bar, d-bar tau*,
waypoints, train/val loss against epochs) that the report plots as the paper's Fig. 8,
and ``transfer.json`` beside them: the first target's record (what REPORT.md reads)
with every target's summary under ``targets``.
"""

from __future__ import annotations

import logging
import shutil
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

from common.config import to_dict
from common.errors import BcpilotError
from common.jsonio import read_json, write_json_atomic
from common.trackfile import load_track

from . import evaluate, scoring
from .dagger import fly_candidates, policy_path_for, run_dagger
from .demo_config import TransferConfig
from .executors import ExecutorConfig
from .fdm_compare import step_responses
from .kept import file_sha, fly_kept, json_kept, key, step_kept

log = logging.getLogger("training.experiments.transfer")


def _run(cmd: list[str], what: str) -> None:
    log.info("%s: %s", what, " ".join(cmd))
    if subprocess.run(cmd).returncode != 0:
        raise BcpilotError(f"{what} failed: {' '.join(cmd)}")


def epoch_checkpoint(model: Path, epoch: int) -> Path:
    """The checkpoint ``training train --save-every`` keeps for ``epoch``."""
    return model.with_name(f"{model.stem}.epoch{epoch:03d}.pt")


def run_transfer(
    cfg: TransferConfig,
    *,
    base_policy: Path,
    base_aircraft: str,
    out_dir: Path,
    train_config: str,
    preprocess_config: str,
    workers: int | None,
    demo_bridge_config: str | None = evaluate.EVAL_BRIDGE_CONFIG,
    recipe: str | None = None,
    executor: ExecutorConfig | None = None,
    fresh: bool = False,
) -> dict:
    """Policy A (fine-tuned from ``base_policy``) against B (random init) on every target of
    ``cfg.aircraft``, each in ``out_dir/NAME/`` (``run_target``); returns the record written
    to ``out_dir/transfer.json``: the first target's, with each target's summary under
    ``targets``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    kw = dict(base_policy=base_policy, base_aircraft=base_aircraft, train_config=train_config,
              preprocess_config=preprocess_config, workers=workers,
              demo_bridge_config=demo_bridge_config, recipe=recipe, executor=executor,
              fresh=fresh)  # fmt: skip
    results = {ac: run_target(cfg, ac, out_dir=out_dir / ac, **kw) for ac in cfg.targets}
    first = results[cfg.targets[0]]
    summary = {
        ac: {
            "transfer_json": str(out_dir / ac / "transfer.json"),
            "comparison": r["comparison"],
            "zero_shot": r["curves"]["A"][0]["aggregate"],
            "final_a": r["curves"]["A"][-1]["aggregate"],
            "selection": r["selection"],
            "final_policy": r["final_policy"],
            "against_zero_shot": r["against_zero_shot"],
            "final_tasks": {t: v["aggregate"] for t, v in r["final_tasks"].items()},
        }
        for ac, r in results.items()
    }
    result = {**first, "targets": summary}
    write_json_atomic(out_dir / "transfer.json", result)
    return result


def run_target(
    cfg: TransferConfig,
    aircraft: str,
    *,
    base_policy: Path,
    base_aircraft: str,
    out_dir: Path,
    train_config: str,
    preprocess_config: str,
    workers: int | None,
    demo_bridge_config: str | None = evaluate.EVAL_BRIDGE_CONFIG,
    recipe: str | None = None,
    executor: ExecutorConfig | None = None,
    fresh: bool = False,
) -> dict:
    """The study on one target ``aircraft``: its expert data is flown with
    ``demo_bridge_config`` and made into a dataset with ``preprocess_config``; A and B train
    with ``train_config`` (``recipe`` names them). Work whose inputs did not change is kept
    (``kept``; ``fresh`` redoes it all). Writes ``out_dir/transfer.json``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    py = [sys.executable, "-m", "training"]

    # 1. How different is the second FDM?
    fdm = {ac: step_responses(ac, workdir=out_dir / "fdm") for ac in (base_aircraft, aircraft)}

    # 2. Expert data with the second FDM.
    kw = dict(aircraft=aircraft, task="task1", flights=cfg.demo_flights,
              laps=cfg.demo_laps_per_flight, seed0=cfg.demo_seed, out_dir=out_dir / "demos",
              bridge_config=demo_bridge_config)  # fmt: skip
    res = json_kept(
        out_dir / "demos" / "demos.json",
        key([asdict(s) for s in evaluate.expert_specs(**kw)]),
        lambda: evaluate.expert_flights(**kw, workers=workers, executor=executor),
        fresh=fresh,
    )
    demos, demo_agg = res["runs"], res["aggregate"]
    good = [r["tlog"] for r in demos if r["completed"]]
    if not good:
        raise BcpilotError(
            f"no expert flight on {aircraft} completed; cannot run the transfer study"
        )
    dataset = out_dir / "dataset.npz"
    cmd = py + ["dataset", *good, "--out", str(dataset), "--config", preprocess_config]
    step_kept(out_dir / "dataset.key.json", key([cmd, res["key"]]), [dataset],
              lambda: _run(cmd, "transfer dataset"), fresh=fresh, what="transfer dataset")  # fmt: skip

    # 3. Policy A (fine-tuned) and B (random init), checkpoints at the study's epochs.
    epochs = sorted(set(cfg.epochs))
    save = ",".join(str(e) for e in sorted({0, *epochs}))
    max_epoch = max(epochs)
    model_a, model_b = out_dir / "A" / "policy_a.pt", out_dir / "B" / "policy_b.pt"
    common = ["--config", train_config, "--epochs", str(max_epoch), "--save-every", save]
    levers = cfg.finetune.args()
    trainings = [
        ("train B", model_b, py + ["train", str(dataset), "--out", str(model_b), *common],
         [dataset]),
    ]  # fmt: skip
    dagger_rec = None
    if cfg.dagger is None:
        trainings.insert(0, (
            "finetune A", model_a,
            py + ["finetune", str(base_policy), str(dataset), "--out", str(model_a), *common,
                  *levers],
            [dataset, base_policy],
        ))  # fmt: skip
    else:  # DAgger on the target from the base: every round fine-tunes the base
        dagger_rec = run_dagger(
            good, out_dir / "A_dagger", cfg.dagger, aircraft=aircraft, task="task1",
            preprocess_config=preprocess_config, train_config=train_config,
            flight_seed=cfg.dagger_seed, epochs=max_epoch, bridge_config=demo_bridge_config,
            workers=workers, base_policy=base_policy,
            finetune_args=[*levers, "--save-every", save], executor=executor, fresh=fresh,
        )  # fmt: skip
        model_a = Path(dagger_rec["rounds"][-1]["policy"])
        log.info("transfer %s: A is DAgger round %d's fine-tune (%s)", aircraft,
                 cfg.dagger.rounds, model_a)  # fmt: skip
    for what, model, cmd, reads in trainings:
        outputs = [model, model.with_suffix(".history.json")]
        outputs += [epoch_checkpoint(model, e) for e in sorted({0, *epochs})]
        step_kept(model.with_name("train.key.json"), key([cmd, [file_sha(f) for f in reads]]),
                  outputs, lambda cmd=cmd, what=what: _run(cmd, what), fresh=fresh, what=what)  # fmt: skip

    # 4. Fly every checkpoint on the second FDM.
    points = [("A", 0, epoch_checkpoint(model_a, 0))]
    points += [
        (name, e, epoch_checkpoint(m, e))
        for name, m in (("A", model_a), ("B", model_b))
        for e in epochs
    ]
    expert_xyz = evaluate.expert_positions(dataset, "task1")
    all_specs, owners = [], []
    for name, epoch, ckpt in points:
        specs = evaluate.evaluation_specs(
            pilot=evaluate.pilot_arg(str(ckpt)), task="task1", out_dir=out_dir / "flights",
            runs=cfg.runs, seed0=cfg.seed, aircraft=aircraft, waypoints=cfg.max_waypoints,
            prefix=f"{name}_e{epoch:03d}_",
        )  # fmt: skip
        all_specs += specs
        owners += [(name, epoch)] * len(specs)
    runs = fly_kept(
        [({}, spec, expert_xyz) for spec in all_specs],
        out_dir / "flights.json",
        fresh=fresh,
        workers=workers,
        desc="transfer flights",
        executor=executor,
    )

    curves: dict[str, list[dict]] = {"A": [], "B": []}
    histories = {
        "A": read_json(model_a.with_suffix(".history.json")),
        "B": read_json(model_b.with_suffix(".history.json")),
    }
    for name, epoch, _ in points:
        rs = [r for r, o in zip(runs, owners, strict=True) if o == (name, epoch)]
        agg = scoring.aggregate(rs, seed=cfg.seed)
        hist = histories[name]
        curves[name].append({
            "epoch": epoch,
            "aggregate": agg,
            "runs": rs,
            "train_loss": _history_at(hist, "train_loss", epoch),
            "val_loss": _history_at(hist, "val_loss", epoch),
        })  # fmt: skip
    # 5. Closed-loop selection against epoch 0 (the zero-shot base).
    final_a = epoch_checkpoint(model_a, max_epoch)
    selection = None
    kept_policy = final_a
    if cfg.select_against_zero_shot:
        flown, best = fly_candidates(
            [Path(base_policy), final_a], out_dir / "select", aircraft=aircraft, task="task1",
            runs=cfg.select_flights, flight_seed=cfg.select_seed, waypoints=cfg.max_waypoints,
            bridge_config=evaluate.EVAL_BRIDGE_CONFIG, workers=workers, progress=True,
            executor=executor, fresh=fresh,
        )  # fmt: skip
        names = ("zero-shot", "A")
        kept_policy = (Path(base_policy), final_a)[best]
        selection = {
            "candidates": [
                {"policy": n, "path": str(pth), "flights": f}
                for n, pth, f in zip(names, (base_policy, final_a), flown, strict=True)
            ],
            "kept": names[best],
            "seeds": [cfg.select_seed + k for k in range(cfg.select_flights)],
        }
        log.info("transfer %s: closed-loop selection kept %s", aircraft, names[best])
    final = out_dir / "final.pt"
    for src, dst in ((kept_policy, final), (policy_path_for(kept_policy), policy_path_for(final))):
        if dst.is_file() and file_sha(dst) == file_sha(src):
            continue  # a rerun that kept the same policy leaves the file as it was
        tmp = dst.with_name(f".{dst.name}.tmp")
        shutil.copyfile(src, tmp)
        tmp.replace(dst)

    # 6. The kept policy on the target's evaluation tasks (issue 20: completion, tasks 1-3).
    final_tasks = fly_final_tasks(cfg, aircraft, final, expert_data=dataset,
                                  out_dir=out_dir / "final_tasks", workers=workers,
                                  executor=executor, fresh=fresh)  # fmt: skip

    config = {k: to_dict(getattr(cfg, k)) for k in cfg.__dataclass_fields__}
    result = {
        "aircraft": aircraft,
        "config": {**config, "aircraft": aircraft},
        "selection": selection,
        "final_policy": str(final),
        "dagger": dagger_rec,
        "recipe": {
            "name": recipe,
            "base_policy": str(base_policy),
            "base_aircraft": base_aircraft,
            "train_config": train_config,
            "preprocess_config": preprocess_config,
            "demo_bridge_config": demo_bridge_config,
            "finetune_args": levers,
        },  # fmt: skip
        "comparison": compare_a_b(curves),
        "against_zero_shot": compare_zero_shot(curves),
        "final_tasks": final_tasks,
        "fdm_comparison": fdm,
        "expert": {"aggregate": demo_agg, "runs": demos},
        "curves": curves,
        "histories": histories,
        "max_waypoints": cfg.max_waypoints,
    }
    write_json_atomic(out_dir / "transfer.json", result)
    return result


def compare_a_b(curves: dict[str, list[dict]]) -> dict:
    """At the epochs both policies were flown: where A's d-bar is lower than B's (a point
    where only one completed any pass counts for that one), and waypoints reached in all."""
    a = {p["epoch"]: p["aggregate"] for p in curves["A"]}
    b = {p["epoch"]: p["aggregate"] for p in curves["B"]}
    common = sorted(set(a) & set(b))
    wins = []
    for e in common:
        da, db = a[e].get("d_bar_m"), b[e].get("d_bar_m")
        da = float("inf") if da is None or da != da else da
        db = float("inf") if db is None or db != db else db
        if da < db:
            wins.append(e)
    reached = {k: sum(v[e]["waypoints_reached"] for e in common) for k, v in (("A", a), ("B", b))}
    return {"epochs": common, "a_better_d_bar_at": wins, "a_better_points": len(wins),
            "points": len(common), "waypoints_reached": reached}  # fmt: skip


def fly_final_tasks(
    cfg: TransferConfig,
    aircraft: str,
    policy: Path,
    *,
    expert_data: Path,
    out_dir: Path,
    workers: int | None,
    executor: ExecutorConfig | None = None,
    fresh: bool = False,
) -> dict[str, dict]:
    """``policy`` on every task of ``cfg.final_tasks`` on ``aircraft``, ``cfg.final_runs``
    seeded runs each (seeds ``cfg.final_seed``...), the evaluation bridge config; returns
    {task: {"config", "aggregate", "runs", "n_waypoints"}} like the demo's evaluation."""
    if not cfg.final_tasks:
        return {}
    pilot = evaluate.pilot_arg(str(policy))
    specs, owners = [], []
    for t in cfg.final_tasks:
        ts = evaluate.evaluation_specs(
            pilot=pilot, task=t.task, out_dir=out_dir / t.task, runs=cfg.final_runs,
            seed0=cfg.final_seed, aircraft=aircraft, laps=t.laps,
            waypoints=t.waypoints if t.laps is None else None, prefix=f"{t.task}_",
        )  # fmt: skip
        xyz = evaluate.expert_positions(expert_data, t.task)
        specs += [({}, spec, xyz) for spec in ts]
        owners += [t.task] * len(ts)
    # A flight's key holds the policy file's content (``final.pt`` keeps its name when the
    # selection changes its mind).
    runs = fly_kept(specs, out_dir / "flights.json", fresh=fresh, workers=workers,
                    desc=f"final policy on {aircraft}", executor=executor)  # fmt: skip
    out: dict[str, dict] = {}
    for t in cfg.final_tasks:
        rs = [r for r, o in zip(runs, owners, strict=True) if o == t.task]
        agg = scoring.aggregate(rs, seed=cfg.final_seed)
        scoring.print_table(f"final policy on {t.task} ({aircraft})", agg, rs)
        out[t.task] = {"config": to_dict(t), "aggregate": agg, "runs": rs,
                       "n_waypoints": load_track(evaluate.task_path(t.task))[0].n_waypoints}  # fmt: skip
    return out


INTERVAL_Z = 1.96
"""Half-width of the intervals that compare A with zero-shot, in bootstrap sigmas (95 %)."""


def compare_zero_shot(curves: dict[str, list[dict]], z: float = INTERVAL_Z) -> dict:
    """A at every flown epoch >= 1 against A at epoch 0 (the untouched policy), on d-bar with
    ``z``-sigma bootstrap intervals: ``better`` where A's interval lies wholly below
    zero-shot's, ``worse`` wholly above (or A passed no waypoint where zero-shot did),
    ``within`` where they overlap. Issue 20's goals: no ``worse`` point, and the last epoch
    ``better``."""
    pts = curves["A"]
    zero = next((p for p in pts if p["epoch"] == 0), None)
    if zero is None:
        return {}

    def interval(agg: dict) -> tuple[float, float, float]:
        d, sd = agg.get("d_bar_m"), agg.get("d_bar_bootstrap_std_m")
        d = float("inf") if d is None or d != d else float(d)
        sd = 0.0 if sd is None or sd != sd else float(sd)
        return d, d - z * sd, d + z * sd

    d0, lo0, hi0 = interval(zero["aggregate"])
    points = []
    for p in pts:
        if p["epoch"] == 0:
            continue
        d, lo, hi = interval(p["aggregate"])
        verdict = "better" if hi < lo0 else "worse" if lo > hi0 else "within"
        points.append({"epoch": p["epoch"], "d_bar_m": d, "low_m": lo, "high_m": hi,
                       "verdict": verdict, **_completion(p["aggregate"])})  # fmt: skip
    last = points[-1]["verdict"] if points else None
    return {
        "z": z,
        "zero_shot": {"d_bar_m": d0, "low_m": lo0, "high_m": hi0, **_completion(zero["aggregate"])},
        "points": points,
        "worse_at": [q["epoch"] for q in points if q["verdict"] == "worse"],
        "better_at": [q["epoch"] for q in points if q["verdict"] == "better"],
        "last_epoch_verdict": last,
    }


def _completion(agg: dict) -> dict:
    """Runs completed of runs flown: d-bar counts passes, so a policy that passes waypoints
    tightly and then leaves the altitude band needs this beside its verdict."""
    return {"completed_runs": agg.get("completed_runs"), "runs": agg.get("runs")}


def _history_at(history: dict, key: str, epoch: int) -> float | None:
    """Loss after ``epoch`` epochs from a training history (epoch 0 = initial weights)."""
    epochs = history.get("epoch") or []
    values = history.get(key) or []
    for e, v in zip(epochs, values, strict=False):
        if e == epoch:
            return v
    return None
