"""The reliability study's Markdown tables (STUDY.md, REPORT.md): one row per recipe and
task, and per demonstration set."""

from __future__ import annotations

import math

from .study_config import task_label


def _finite(v) -> bool:
    """A number that is not NaN (JSON writes NaN as null, so None counts as missing)."""
    return v is not None and math.isfinite(v)


def _ci(pair, nd: int = 0, scale: float = 1.0) -> str:
    lo, hi = pair
    if not (_finite(lo) and _finite(hi)):
        return "n/a"
    return f"{scale * lo:.{nd}f}-{scale * hi:.{nd}f}"


def _f(v, nd: int = 0, unit: str = "") -> str:
    return f"{v:.{nd}f}{unit}" if _finite(v) else "n/a"


def markdown_table(result: dict) -> list[str]:
    """The headline table: one row per recipe and task."""
    L = ["| recipe | task | completed | 95 % CI | d̄ completed runs (95 % CI over sets) | "
         "IQM d̄ | d̄τ* | sets all completed | failures |",
         "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, row in result["recipes"].items():
        for t in result["tasks"]:
            s = row["tasks"][t["task"]]
            fails = ", ".join(f"{k} {v}" for k, v in sorted(s["failure_kinds"].items())) or "-"
            L.append(
                f"| {name} | {task_label(t)} | {s['completed']}/{s['runs']} "
                f"({_f(100 * s['completion'] if _finite(s['completion']) else None)} %) | "
                f"{_ci(s['completion_ci95'], scale=100)} % | "
                f"{_f(s['d_bar_completed_m'], unit=' m')} ({_ci(s['d_bar_completed_ci95_m'])}) | "
                f"{_f(s['d_bar_completed_iqm_m'], unit=' m')} | {_f(s['d_tau_completed_m'], unit=' m')} | "
                f"{s['sets_all_completed']}/{result['sets']} | {fails} |"
            )
    return L


def per_set_tables(result: dict) -> list[str]:
    L = []
    for name, row in result["recipes"].items():
        L += ["", f"Recipe `{name}` per demonstration set (completed / runs, d̄ over completed runs):",
              "", "| set | demo seeds | train seed | " + " | ".join(task_label(t) for t in result["tasks"]) + " |",
              "|---|---|---|" + "---|" * len(result["tasks"])]  # fmt: skip
        for j in range(result["sets"]):
            cells = []
            for t in result["tasks"]:
                ps = row["tasks"][t["task"]]["per_set"][j]
                cells.append(
                    f"{ps['completed']}/{ps['runs']}, {_f(ps['d_bar_completed_m'], unit=' m')}"
                )
            by = result.get("demo_seeds_by_recipe", {}).get(name) or result["demo_seeds"]
            seeds = by.get(j, by.get(str(j)))
            L.append(f"| {j} | {', '.join(map(str, seeds))} | {result['train_seeds'][j]} | "
                     + " | ".join(cells) + " |")  # fmt: skip
    return L
