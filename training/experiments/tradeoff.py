"""A lever's trade-off curve: reliability and the likeness figures against its setting.

``python -m training likeness-curve --study runs/R/study.json --point 0=ROW_A --point 0.2=ROW_B``
reads the rows of finished studies (their ``study.json``: completion per task from the
reliability study, the "flies like its pilot" figures from its likeness section) and puts
them side by side, one point per setting of a lever, so that issue 19's question "does the
lever trade reliability for fidelity, or one fidelity figure for another?" is answered by a
curve instead of by reading tables. Nothing is flown or trained: every figure is the study's
own, and the curve names the study (and its repeat command) each point came from.

A point is ``SETTING=RECIPE`` (the recipe read from the first ``--study``) or
``SETTING=RECIPE@PATH/study.json`` (from that study: points of one curve may come from
several runs, as long as they share the tasks and the evaluation flights, which is checked).
``SETTING`` is the lever's value: numbers are plotted on a numeric axis, anything else as
categories in the order given.

Per point and task: completion (with its Wilson 95 % interval), the d-bar ratio, the
like-for-like d-bar tau* ratio, the discriminator's AUC (per task, and pooled over the tasks
with its 95 % interval), the roll overshoot and reaction time against the expert's
interquartile range, and issue 19's goals checked for each. Outputs in ``--out``:
``curve.json``, ``CURVE.md`` (a table and the commands that repeat the studies) and
``curve.png``.
"""

from __future__ import annotations

import argparse
import logging
import math
import shlex
import sys
from pathlib import Path

from common.atomic import atomic_write
from common.errors import BcpilotError, ConfigError
from common.jsonio import read_json, write_json_atomic

log = logging.getLogger("training.experiments.tradeoff")

#: issue 19, section 2: completion >= 95 % on every task, d-bar within 0.67-1.5x of the
#: expert's, d-bar tau* ratio <= 1.5, AUC <= 0.65, overshoot and reaction inside the expert's IQR
GOALS = {"completion": 0.95, "d_bar_ratio": (0.67, 1.5), "d_tau_ratio": 1.5, "auc": 0.65}
BEHAVIOUR = ("roll_overshoot_deg", "reaction_s")


def parse_point(text: str, default_study: str | None) -> tuple[str, str, str]:
    """``SETTING=RECIPE[@STUDY]`` -> (setting, recipe, study path)."""
    setting, eq, rest = text.partition("=")
    recipe, at, study = rest.partition("@")
    if not eq or not setting.strip() or not recipe.strip() or (at and not study.strip()):
        raise ConfigError(f"--point {text!r}: expected SETTING=RECIPE or SETTING=RECIPE@STUDY.json")
    study = study.strip() if at else default_study
    if study is None:
        raise ConfigError(f"--point {text!r} names no study and no --study was given")
    return setting.strip(), recipe.strip(), study


def _eval_flights(study: dict) -> tuple:
    """What a point's figures are measured on: the tasks and the evaluation seeds."""
    return (_tasks_of(study), tuple(study.get("eval_seeds") or ()))


def _tasks_of(study: dict) -> tuple:
    return tuple((t["task"], t.get("laps"), t.get("waypoints")) for t in study["tasks"])


def _num(v) -> float:
    """A figure read back from JSON: null (a NaN when written) -> NaN."""
    return math.nan if v is None else float(v)


#: Figures this close count as equal when checked against the expert's range: the reaction
#: times are differences of stamps (whole 0.1 s frames, read from ms), so one frame can come
#: out as 0.0999999999999 for the clone and 0.1000000000001 for the expert.
TIE_TOLERANCE = 1e-9


def _in_iqr(value: float, stats: dict) -> bool | None:
    lo, hi = (_num(v) for v in stats.get("iqr") or [None, None])
    if any(not math.isfinite(v) for v in (value, lo, hi)):
        return None
    return bool(lo - TIE_TOLERANCE <= value <= hi + TIE_TOLERANCE)


def point_figures(study: dict, recipe: str) -> dict:
    """One point: the recipe's completion and likeness figures per task, and the goals met."""
    if recipe not in study.get("recipes", {}):
        raise ConfigError(
            f"the study has no recipe {recipe!r} (it has: {', '.join(study.get('recipes', {}))})"
        )
    lk = (study.get("likeness") or {}).get("recipes", {}).get(recipe)
    if lk is None:
        raise ConfigError(
            f"the study has no likeness figures for {recipe!r}: was it run with expert_row: true?"
        )
    tasks: dict = {}
    for t, rel in study["recipes"][recipe]["tasks"].items():
        f = lk["tasks"][t]
        row = {
            "runs": rel["runs"],
            "completed": rel["completed"],
            "completion": rel["completion"],
            "completion_ci95": rel["completion_ci95"],
            "d_bar_ratio": _num(f["d_bar_ratio"]),
            "d_tau_ratio": _num(f["d_tau_ratio"]),
            "auc": _num(f["discriminator"]["auc"]),
            "auc_ci95": [_num(v) for v in f["discriminator"]["auc_ci95"]],
        }
        for m in BEHAVIOUR:
            row[m] = _num(f["clone"][m]["median"])
            row[f"expert_{m}_iqr"] = [_num(v) for v in f["expert"][m]["iqr"]]
        lo, hi = GOALS["d_bar_ratio"]
        row["goals"] = {  # a NaN figure meets no goal
            "completion": bool(rel["completion"] >= GOALS["completion"]),
            "d_bar_ratio": bool(lo <= row["d_bar_ratio"] <= hi),
            "d_tau_ratio": bool(row["d_tau_ratio"] <= GOALS["d_tau_ratio"]),
            "auc": bool(row["auc"] <= GOALS["auc"]),
            **{m: _in_iqr(row[m], f["expert"][m]) for m in BEHAVIOUR},
        }
        tasks[t] = row
    pooled = lk["all_tasks"]
    met = [v for r in tasks.values() for v in r["goals"].values() if v is not None]
    return {"tasks": tasks, "auc_pooled": _num(pooled["auc"]),
            "auc_pooled_ci95": [_num(v) for v in pooled["auc_ci95"]],
            "goals_met": int(sum(met)), "goals_checked": len(met)}  # fmt: skip


def build_curve(points: list[tuple[str, str, str]], lever: str) -> dict:
    """The curve of ``points`` ((setting, recipe, study path), in order)."""
    if len(points) < 2:
        raise ConfigError("a curve needs at least two --point")
    if len({p[0] for p in points}) != len(points):
        raise ConfigError("two --point give the same setting")
    studies: dict[str, dict] = {}
    for _, _, path in points:
        if path not in studies:
            if not Path(path).is_file():
                raise ConfigError(f"{path}: no such study.json (run the study first)")
            studies[path] = read_json(Path(path))
    flights = {path: _eval_flights(s) for path, s in studies.items()}
    if len(set(flights.values())) > 1:
        raise ConfigError("the studies were evaluated on different tasks or seeds: "
                          + "; ".join(f"{p}: {v}" for p, v in flights.items()))  # fmt: skip
    numeric = all(_is_number(s) for s, _, _ in points)
    out = []
    for setting, recipe, path in points:
        try:
            figures = point_figures(studies[path], recipe)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}") from None
        out.append({"setting": float(setting) if numeric else setting, "recipe": recipe,
                    "study": path, **figures})  # fmt: skip
    first = studies[points[0][2]]
    return {
        "lever": lever,
        "numeric": numeric,
        "tasks": [t[0] for t in _tasks_of(first)],
        "seed_range": first.get("seed_range"),
        "points": out,
        "studies": {p: s.get("command") for p, s in studies.items()},
        "goals": {k: list(v) if isinstance(v, tuple) else v for k, v in GOALS.items()},
    }


def _is_number(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _n(v, nd: int = 2) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.{nd}f}"


def _done(r: dict) -> str:
    return f"{r['completed']}/{r['runs']}"


def markdown(curve: dict, command: str) -> str:
    ts = curve["tasks"]
    lines = [f"# Trade-off: {curve['lever']} ({curve['seed_range']} seeds)", "",
             f"Repeat: `{command}`", "", "From the studies (repeat each first):", ""]  # fmt: skip
    lines += [f"- `{p}`: `{c}`" for p, c in curve["studies"].items()]
    lines += ["", "Tasks " + " / ".join(ts) + "; **bold**: issue 19's goal met on that task "
              "(completion >= 95 %, d-bar ratio 0.67-1.5, d-bar tau* ratio <= 1.5, AUC <= 0.65, "
              "overshoot and reaction inside the expert's interquartile range).", "",
              f"| {curve['lever']} | recipe | completed | d-bar ratio | d-bar tau* ratio | AUC per task; "
              "pooled (95 % CI) | roll overshoot deg | reaction s | goals met |",
              "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip

    def cell(p: dict, key: str, fmt) -> str:
        parts = []
        for t in ts:
            r = p["tasks"][t]
            s = fmt(r)
            parts.append(f"**{s}**" if r["goals"].get(key) else s)
        return " / ".join(parts)

    columns = {
        "completion": _done,
        "d_bar_ratio": lambda r: _n(r["d_bar_ratio"]),
        "d_tau_ratio": lambda r: _n(r["d_tau_ratio"]),
        "auc": lambda r: _n(r["auc"]),
        "roll_overshoot_deg": lambda r: _n(r["roll_overshoot_deg"], 1),
        "reaction_s": lambda r: _n(r["reaction_s"], 1),
    }
    for p in curve["points"]:
        c = {k: cell(p, k, fmt) for k, fmt in columns.items()}
        lo, hi = p["auc_pooled_ci95"]
        lines.append(
            f"| {p['setting']} | {p['recipe']} | {c['completion']} | {c['d_bar_ratio']} "
            f"| {c['d_tau_ratio']} | {c['auc']}; {_n(p['auc_pooled'])} ({_n(lo)}-{_n(hi)}) "
            f"| {c['roll_overshoot_deg']} | {c['reaction_s']} "
            f"| {p['goals_met']}/{p['goals_checked']} |"
        )
    lines += ["", "![curve](curve.png)"]
    return "\n".join(lines) + "\n"


def write_curve(curve: dict, out: Path, command: str, plot: bool = True) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [write_json_atomic(out / "curve.json", {**curve, "command": command})]
    with atomic_write(out / "CURVE.md", "w") as fh:
        fh.write(markdown(curve, command))
    paths.append(out / "CURVE.md")
    if plot:
        from . import plots  # matplotlib only when plotting

        paths.append(plots.curve_plot(out / "curve.png", curve))
    return paths


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--study", default=None,
                   help="a finished study's study.json: where a --point without @STUDY is read")  # fmt: skip
    p.add_argument("--point", action="append", required=True, metavar="SETTING=RECIPE[@STUDY]",
                   help="one point of the curve, in order (at least two)")  # fmt: skip
    p.add_argument("--lever", default="setting", help="the lever's name, for the axis and table")
    p.add_argument("--out", required=True, help="folder for curve.json, CURVE.md and curve.png")
    p.add_argument("--no-plot", action="store_true", help="skip curve.png")


def run(args: argparse.Namespace) -> int:
    command = "python -m training likeness-curve " + shlex.join(sys.argv[2:])
    try:
        points = [parse_point(t, args.study) for t in args.point]
        curve = build_curve(points, args.lever)
        paths = write_curve(curve, Path(args.out), command, plot=not args.no_plot)
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    for p in curve["points"]:
        log.info("%s = %s (%s): AUC pooled %s, goals met %d/%d", curve["lever"], p["setting"],
                 p["recipe"], _n(p["auc_pooled"]), p["goals_met"], p["goals_checked"])  # fmt: skip
    log.info("wrote %s", ", ".join(str(p) for p in paths))
    return 0
