"""``python -m baselines.compare``: imitation's BC and DAgger beside bcpilot's, one demonstration set.

Runs from the main environment (``.venv``); the imitation steps run in ``.venv-baselines``
(``make baselines``). Every stage is a documented command, its wall time goes to
``RUN/timings.json``, and a stage whose output exists is kept (delete it to redo it):

    demos     python -m training eval expert --task task1 --laps 1 --runs 6 --seed DEMO
                  --bridge-config configs/bridge/bcpilot_demonstrations.yaml   (the bcpilot recipe's)
    dataset   python -m training dataset RUN/demos/flights/*.tlog --labels auto
    bcpilot   python -m training dagger ... --config configs/train/bcpilot.yaml --rounds 2
                  (round 0 is bcpilot's BC, policy.pt its DAgger: docs/training.md section 6)
    imitation .venv-baselines/bin/python -m baselines.imitation_bc bc|dagger RUN/data.npz
    eval      python -m training eval POLICY --task taskN --runs N --seed EVAL --expert-data RUN/data.npz
              (task1 and task2 9 laps, task3 10 waypoints: the study's tasks)
    summary   RUN/baselines.json and RUN/BASELINES.md: per policy and task, runs completed,
              d-bar and d-bar tau* over the completed runs, failures, training time

One demonstration set and one policy per algorithm, so the rows are not the reliability
study's K x N figures; the evaluation seeds are the study's dev seeds by default.
"""

from __future__ import annotations

import argparse
import datetime
import json
import logging
import math
import platform
import subprocess
import sys
import time
from pathlib import Path

from common.atomic import atomic_write
from common.errors import BcpilotError
from common.jsonio import read_json, write_json_atomic

log = logging.getLogger("baselines.compare")
STAGES = ("demos", "dataset", "bcpilot", "imitation_bc", "imitation_dagger", "eval", "summary")
BASELINES_PY = ".venv-baselines/bin/python"
DEMO_BRIDGE = "configs/bridge/bcpilot_demonstrations.yaml"
#: (task, eval flag, its value): the study's evaluation tasks.
TASKS = (("task1", "--laps", 9), ("task2", "--laps", 9), ("task3", "--waypoints", 10))


def layout(run: Path) -> dict[str, Path]:
    """Where each stage writes, and the four policies flown."""
    return {
        "demos": run / "demos" / "eval_task1.json",
        "dataset": run / "data.npz",
        "bcpilot": run / "bcpilot_dagger" / "dagger.json",
        "imitation_bc": run / "imitation" / "imitation_bc.train.json",
        "imitation_dagger": run / "imitation" / "imitation_dagger.train.json",
    }


def policies(run: Path) -> dict[str, Path]:
    return {
        "bcpilot BC": run / "bcpilot_dagger" / "round0" / "policy.policy.npz",
        "bcpilot DAgger": run / "bcpilot_dagger" / "policy.policy.npz",
        "imitation BC": run / "imitation" / "imitation_bc.policy.npz",
        "imitation DAgger": run / "imitation" / "imitation_dagger.policy.npz",
    }


def slug(name: str) -> str:
    return name.lower().replace(" ", "_")


class Runner:
    """Runs commands, keeps their wall times in RUN/timings.json."""

    def __init__(self, run: Path) -> None:
        self.path = run / "timings.json"
        self.timings = read_json(self.path) if self.path.is_file() else {}

    def __call__(self, key: str, cmd: list[str], *, ok=(0,)) -> None:
        log.info("%s: %s", key, " ".join(cmd))
        t0 = time.perf_counter()
        code = subprocess.run(cmd).returncode
        if code not in ok:
            raise BcpilotError(f"{key}: exit {code} from {' '.join(cmd)}")
        self.timings[key] = time.perf_counter() - t0
        write_json_atomic(self.path, self.timings)


def run_stages(args: argparse.Namespace) -> None:
    run = Path(args.run_dir)
    run.mkdir(parents=True, exist_ok=True)
    out, pol = layout(run), policies(run)
    todo = args.stages.split(",")
    unknown = sorted(set(todo) - set(STAGES))
    if unknown:
        raise BcpilotError(f"unknown stages {unknown}: use {','.join(STAGES)}")
    py, bpy = [sys.executable, "-m", "training"], [BASELINES_PY, "-m", "baselines.imitation_bc"]
    go = Runner(run)
    data = str(out["dataset"])

    def due(stage: str) -> bool:
        if stage not in todo:
            return False
        if stage in out and out[stage].exists():
            log.info("%s: %s exists, kept", stage, out[stage])
            return False
        return True

    if any(s.startswith("imitation") for s in todo) and not Path(BASELINES_PY).is_file():
        raise BcpilotError(f"{BASELINES_PY} is missing: run `make baselines` first")
    if due("demos"):
        go("demos", [*py, "eval", "expert", "--task", "task1", "--laps", "1", "--runs", "6",
                     "--seed", str(args.demo_seed), "--bridge-config", DEMO_BRIDGE,
                     "--out", str(run / "demos"), "--workers", str(args.workers)], ok=(0, 1))  # fmt: skip
    tlogs = [r["tlog"] for r in read_json(out["demos"])["runs"] if r["completed"]] if out["demos"].exists() else []  # fmt: skip
    if due("dataset"):
        go("dataset", [*py, "dataset", *tlogs, "--out", data, "--labels", "auto", "--no-progress"])
    if due("bcpilot"):
        go("bcpilot", [*py, "dagger", *tlogs, "--out-dir", str(out["bcpilot"].parent),
                       "--rounds", "2", "--flights", "2", "--laps", "2", "--config",
                       "configs/train/bcpilot.yaml", "--bridge-config", DEMO_BRIDGE,
                       "--seed", str(args.demo_seed), "--flight-seed", str(args.dagger_seed),
                       "--workers", str(args.workers)])  # fmt: skip
    if due("imitation_bc"):
        go("imitation_bc", [*bpy, "bc", data, "--out", str(pol["imitation BC"]),
                            "--seed", str(args.imitation_seed)])  # fmt: skip
    if due("imitation_dagger"):
        go("imitation_dagger", [*bpy, "dagger", data, "--out", str(pol["imitation DAgger"]),
                                "--rounds", str(args.dagger_rounds), "--seed", str(args.dagger_seed)])  # fmt: skip
    if "eval" in todo:
        for name, policy in pol.items():
            for task, flag, value in TASKS:
                dest = run / "eval" / slug(name)
                if (dest / f"eval_{task}.json").exists():
                    continue
                if not policy.is_file():
                    raise BcpilotError(f"eval: {name}: no policy file {policy}")
                go(f"eval {name} {task}", [*py, "eval", str(policy), "--task", task, flag, str(value),
                                           "--runs", str(args.runs), "--seed", str(args.eval_seed),
                                           "--expert-data", data, "--out", str(dest),
                                           "--workers", str(args.workers)], ok=(0, 1))  # fmt: skip
    if "summary" in todo:
        res = summarise(run, go.timings, args)
        res["table"] = markdown_table(res)  # REPORT.md shows it as it is
        write_json_atomic(run / "baselines.json", res)
        text = "\n".join(res["table"]) + "\n"
        with atomic_write(run / "BASELINES.md", "w") as fh:
            fh.write(text)
        print(text)


# ---------------------------------------------------------------------------
# Summary
# ---------------------------------------------------------------------------


def training_time(name: str, run: Path, timings: dict) -> dict:
    """Wall time of what produced the policy: for BC the optimisation loop; for DAgger the
    whole loop (flights, relabelling, every round's training)."""
    if name.startswith("imitation"):
        path, key, how = layout(run)[slug(name)], "train_wall_s", "the training code's own timer"
    elif name == "bcpilot BC":
        path = run / "bcpilot_dagger" / "round0" / "policy.history.json"
        key, how = "time_s", "the training loop (the history's time_s)"
    elif "bcpilot" in timings:
        return {"train_wall_s": timings["bcpilot"], "measured": "the dagger command's wall time"}
    else:
        return {"train_wall_s": None, "measured": "not timed"}
    if not path.is_file():
        return {"train_wall_s": None, "measured": f"{path} is missing"}
    value = read_json(path)[key]
    return {"train_wall_s": value[-1] if isinstance(value, list) else value, "measured": how}


def summarise(run: Path, timings: dict, args: argparse.Namespace) -> dict:
    rows = []
    for name in policies(run):
        t = None
        for task, _flag, value in TASKS:
            path = run / "eval" / slug(name) / f"eval_{task}.json"
            if not path.is_file():
                continue
            runs = read_json(path)["runs"]
            done = [r for r in runs if r["completed"]]
            t = t or training_time(name, run, timings)
            rows.append({
                "policy": name, "task": task, "goal": f"{value} {'laps' if task != 'task3' else 'waypoints'}",
                "runs": len(runs), "completed": len(done),
                "d_bar_completed_m": _mean([r["d_bar_m"] for r in done]),
                "d_tau_completed_m": _mean([r.get("d_tau_m") for r in done]),
                "failures": [r.get("failure", r["exit_reason"]) for r in runs if not r["completed"]],
                "seeds": [r["seed"] for r in runs], **t,
            })  # fmt: skip
    return {
        "command": (f"python -m baselines.compare --run-dir {run} --demo-seed {args.demo_seed} "
                    f"--eval-seed {args.eval_seed} --runs {args.runs} --dagger-seed {args.dagger_seed} "
                    f"--imitation-seed {args.imitation_seed} --dagger-rounds {args.dagger_rounds}"),
        "date": datetime.datetime.now().astimezone().isoformat(timespec="minutes"),
        "machine": f"{platform.node()} ({platform.machine()}, {platform.processor() or 'cpu'})",
        "demonstrations": f"6 x 1 lap of task1, expert seeds {args.demo_seed}-{args.demo_seed + 5}, {DEMO_BRIDGE}",
        "eval_seeds": list(range(args.eval_seed, args.eval_seed + args.runs)),
        "rows": rows,
    }  # fmt: skip


def _mean(values) -> float | None:
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    return sum(v) / len(v) if v else None


def _f(v, unit: str = " m") -> str:
    return "n/a" if v is None else f"{v:.0f}{unit}"


def markdown_table(res: dict) -> list[str]:
    L = ["| policy | task | completed | d̄ completed runs | d̄τ* | training time | failures |",
         "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in res["rows"]:
        fails = "; ".join(r["failures"]) or "-"
        L.append(f"| {r['policy']} | {r['task']}, {r['goal']} | {r['completed']}/{r['runs']} | "
                 f"{_f(r['d_bar_completed_m'])} | {_f(r['d_tau_completed_m'])} | "
                 f"{_f(r['train_wall_s'], ' s')} | {fails} |")  # fmt: skip
    return L


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m baselines.compare",
                                description=__doc__.split("\n\n")[0].split(": ", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])  # fmt: skip
    p.add_argument(
        "--run-dir", default="runs/baselines", help="output folder (default runs/baselines)"
    )
    p.add_argument(
        "--stages", default=",".join(STAGES), help=f"comma-separated, of {','.join(STAGES)}"
    )
    p.add_argument("--demo-seed", type=int, default=10000,
                   help="first expert seed, also the training seed (default 10000: dev set 0)")  # fmt: skip
    p.add_argument(
        "--eval-seed", type=int, default=11000, help="first evaluation seed (default 11000: dev)"
    )
    p.add_argument("--runs", type=int, default=2, help="evaluation seeds per task (default 2)")
    p.add_argument("--dagger-seed", type=int, default=12000,
                   help="DAgger flight / environment seed (default 12000: dev)")  # fmt: skip
    p.add_argument("--imitation-seed", type=int, default=0,
                   help="imitation BC's seed (torch weights, batch order; default 0)")  # fmt: skip
    p.add_argument(
        "--dagger-rounds", type=int, default=3, help="imitation DAgger rounds (default 3)"
    )
    p.add_argument("--workers", type=int, default=2, help="parallel flights (default 2)")
    args = p.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )
    try:
        run_stages(args)
    except (BcpilotError, OSError, KeyError, json.JSONDecodeError) as exc:
        log.error("%s", exc)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
